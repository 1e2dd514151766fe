# mddpg-report: the statistical report of training runs and sweeps (mddpg/report/)
#   mddpg-report 'runs=[multirun/train/<time>]'                    # -> outputs/report/<time>/
#   mddpg-report 'runs=[multirun/train/<t1>,outputs/train/<t2>]' out=reports/paper
#   mddpg-report 'runs=[...]' claims=my_claims bootstrap.reps=10000 last_n=50
runs: null          # run folders and/or folders holding runs (sweeps, parallel-seed runs),
                    # searched recursively for metrics.csv
out: null           # the report folder (default outputs/report/<time>)
claims: paper       # conf/report/claims/<name>.yaml (your ./conf first) or a path to a .yaml;
                    # null: no claims table
last_n: 100         # training episodes at the end of each run that score its final performance
window: 50          # episodes of the moving average of the learning curves
min_runs: 5         # a comparison with fewer runs on a side is inconclusive
traces: true        # draw the force traces (Figs. 11-12) of the claims with traces: true
jobs: 2             # processes: 2 computes the claims' verdicts beside the tables and
                    # curves (same numbers, ~20 s of a minute saved; a fork, on Linux only:
                    # elsewhere as 1); 1: one process
bootstrap:
  reps: 2000        # bootstrap resamples (rliable): more give steadier interval bounds, slower
  confidence: 0.95  # coverage of the intervals
  seed: 0           # random state of the resampling: the same runs give the same report
pool:               # keys that do not split variants (and every key below them)
  - seed
  - seeds
  - resume
  - train.progress
  - train.tensorboard
  - train.checkpoint_every
  - train.threads
  - train.parallel_seeds
  - train.parallel_exact
  - train.figures    # which PNGs a run drew (exp=paper: first; by hand: all)
  - objective        # what a tuning sweeper read

hydra:
  job:
    chdir: false
    name: report      # the log file: <report folder>/report.log
  run:
    dir: ${mddpg_new_dir:${mddpg_or:${out},outputs/report/${now:%Y-%m-%d_%H-%M-%S-%f}}}
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},out}  # not a run's folder
