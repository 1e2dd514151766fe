# mddpg-eval-rules: evaluate a rule table at given inputs and print every set's output.
#   mddpg-eval-rules 'at={depth: 10, dz: 1.2, force: 20, moment: 0.5}'
#   mddpg-eval-rules rules=reward/authors_code 'at={depth: [0, 20, 40], dz: 1, force: 30, moment: 1}'
#   mddpg-eval-rules 'at={depth: [0, 20, 40]}' fill=mid     # the other inputs at mid-universe
# Every crisp input of the table must be given in `at` (a number, or a list: one row per entry;
# lists all of one length) unless fill=mid holds the missing ones at the middle of their universe
# (the filled inputs are printed). Nothing is written to disk.
defaults:
  - rules: reward/paper
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_

at: null                  # input name -> a number or a list of numbers
fill: null                # null: every input must be in `at`; mid: hold missing ones mid-universe

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: .
