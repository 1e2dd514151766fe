# mddpg-plot-rules: membership functions, rule surfaces and cascade slices of a rule table.
#   mddpg-plot-rules                                   # the default table, rules/reward/paper.yaml
#   mddpg-plot-rules rules=reward/authors_code
#   mddpg-plot-rules rules.sets.reward.and=min +plot.fixed.dz=0.5   # (+: plot.fixed is empty here)
defaults:
  - rules: reward/paper
  - _self_

plot:
  resolution: 81          # grid points per axis of a surface
  dpi: 110
  # cascade slices: the final output over two crisp inputs, the others held at plot.fixed
  # (null: every pair of crisp inputs)
  slices: null
  fixed: {}               # crisp input -> value for slices and surfaces of n>2-input sets;
                          # inputs not given are held at the middle of their universe

hydra:
  job:
    chdir: false
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},${hydra.mode}}  # not a run's folder
  run:
    dir: ${mddpg_new_dir:outputs/plot_rules/${now:%Y-%m-%d_%H-%M-%S-%f}}
  sweep:
    dir: multirun/plot_rules/${now:%Y-%m-%d_%H-%M-%S-%f}
