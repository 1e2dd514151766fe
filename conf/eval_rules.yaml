# mddpg-eval-rules: evaluate a rule table at given inputs and print every set's output.
#   mddpg-eval-rules 'at={depth: 10, dz: 1.2, force: 20, moment: 0.5}'
#   mddpg-eval-rules rules=reward/authors_code 'at={depth: [0, 20, 40], dz: 1, force: 30, moment: 1}'
# Inputs not given in `at` are held at the middle of their universe. Nothing is written to disk.
defaults:
  - rules: reward/paper
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_

at: null

hydra:
  searchpath:
    - file://${mddpg_root:}
  job:
    chdir: false
  output_subdir: null
  run:
    dir: .
