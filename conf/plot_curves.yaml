# mddpg-plot-curves: learning curves of runs and sweeps (see mddpg/analysis/plot_curves.py)
runs: null          # list of run folders and/or folders containing runs (a sweep)
window: 50          # episodes of the rolling mean
pool: [seed]        # overrides that do not split groups: runs differing only in these are pooled
each: true          # also one panel figure per run

hydra:
  job:
    chdir: false
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},${hydra.mode}}  # not a run's folder
  run:
    dir: ${mddpg_new_dir:outputs/plot_curves/${now:%Y-%m-%d_%H-%M-%S-%f}}
