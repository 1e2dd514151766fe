# mddpg-train: train MDDPG (Sections II-IV) and compare it with the P controller alone.
#   mddpg-train                                        # dual peg, fuzzy reward, feedback, 1000 episodes
#   mddpg-train task=single_peg reward=time exploration=ou seed=3 train.episodes=300
#   mddpg-train train.updates_every=1 train.updates=50 # the robot's schedule: 50 updates per episode
#   mddpg-train rules/reward@reward_rules=authors_code rules/controller@controller=authors_code
#   mddpg-train exp=authors_code                       # the authors' code as one experiment
#   mddpg-train -m seed=0,1,2,3,4                      # a sweep (multirun)
#   mddpg-train resume=outputs/train/<run folder> train.episodes=2000
#   mddpg-train seeds=16                               # seeds 0..15 in lockstep, one process
#   mddpg-train task=triple_peg init_from=outputs/train/<run folder>   # transfer
#   mddpg-train -m exp=fig7                            # a paper figure: variants x 20 seeds
defaults:
  - /rules/reward@reward_rules: paper
  - /rules/controller@controller: paper_sim
  - /rules/exploration@exploration_rules: paper
  - task: dual_peg
  - reward: fuzzy
  - exploration: feedback
  - _self_
  - env: sim                 # sim | robot (conf/env/robot.yaml: a robot over TCP/IP)
  - exp: null                # a whole experiment (conf/exp/*.yaml), e.g. exp=authors_code
  - variant: null            # one variant of the paper's experiments (conf/variant/*.yaml);
                             # exp=fig7 etc. sweep over them
  - override hydra/launcher: joblib   # -m: one job per core (conf/hydra/launcher/ for others)

seed: 0
seeds: 1                     # train seeds seed .. seed+seeds-1 of this config together
                             # (train.parallel_seeds); each writes <run>/seed_<k>/
resume: null                 # a run folder to continue (its checkpoint.pt)
init_from: null              # transfer: a run folder whose actor and critic (and targets)
                             # start this run; the optimisers start fresh
init_replay: false           # with init_from: also start from that run's replay buffer
objective: null              # for sweepers that minimise the app's return (exp=tune_exploration):
                             # steps = IQM of the last-100 training episodes' steps over the seeds,
                             # a failure counting 2 K_max (mddpg/runs/objective.py)

agent:                       # Table I and Section II-C
  actor_hidden: [64, 64]
  critic_state_width: 64     # first-layer branch for the state
  critic_action_width: 64    # first-layer branch for the action
  critic_hidden: [64]
  batch_norm: true
  batch_size: 64
  actor_lr: 1.0e-3
  critic_lr: 1.0e-2
  tau: 1.0e-3
  gamma: 0.95
  critic_l2: 0.0             # the authors' code uses 1e-2
  replay_size: 10000

train:
  episodes: 1000
  updates_every: 10          # episodes between training rounds (Section V-B)
  updates: 50                # gradient updates per round
  warmup: 64                 # transitions in replay before the first update (>= batch size)
  checkpoint_every: 100      # episodes; a checkpoint is also written at the end
  progress: true             # progress bar on stderr
  tensorboard: true          # TensorBoard logs when tensorboard is installed
  threads: 1                 # torch threads (small networks: 1 is fastest)
  parallel_seeds: ${seeds}   # seeds trained in lockstep in this process (batched env and nets)
  parallel_exact: true       # lockstep seeds give their single runs' numbers bit for bit; false:
                             # a faster layout of the stacked update whose float32 rounding
                             # differs (curves statistically the same: docs/parallel.md)
  async_updates: false       # updates in a learner thread beside the collection (the robot:
                             # a round overlaps the next episode; mddpg/runs/async_loop.py)
  figures: all               # PNGs of the run folder (curves.png, eval_*_forces.png): all |
                             # first (parallel seeds: the first seed's folder only; exp=fig*,
                             # paper, transfer: each PNG costs ~1 s, the CSVs are all written) |
                             # none. Draw them later: mddpg-plot-curves, mddpg-eval. A folder
                             # that holds curves.png already gets its PNGs redrawn (never stale)

eval:
  episodes: 50               # the paper's test runs
  start: random              # random | robustness | search | exact (with pose)
  pose: null                 # for start=exact: [Px, Py, Pz, Ox, Oy, Oz] (mm, deg)
  seed: 12345                # start poses and noise of the final comparison
  extra_starts: []           # further start modes evaluated at the end, e.g. [robustness]
                             # (files eval_<start>_episodes.csv, _summary.csv, _forces.png)

hydra:
  job:
    chdir: false
  run:                       # a resumed run writes into its own folder (no new one)
    dir: ${mddpg_run_dir:${resume},outputs/train/${now:%Y-%m-%d_%H-%M-%S-%f}}
  output_subdir: ${mddpg_output_subdir:${resume},${hydra.runtime.output_dir},${hydra.mode}}
                             # .hydra, or .hydra/resume_<time>; a new job into a run's folder
                             # is refused before anything is written there
  callbacks:                 # a -m sweep into a folder holding one, or with a swept key of
    sweep_guard:             # no values, is refused before anything is written
      _target_: mddpg.sweep_guard.SweepGuard
      check_job: mddpg.train.check_new_job   # each swept value checked before any job
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra.job.num}
  job_logging:
    handlers:
      file:
        filename: ${hydra.runtime.output_dir}/train.log
