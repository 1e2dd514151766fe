# @package _global_
# Tuning the numbers that are our choice: the exploration bounds of rules/exploration/paper.yaml
# (B_sigma and B_mu of Eqs. 13-14, theta and epsilon of Eq. 19) have no values in the paper.
# Objective (objective=steps): IQM of the last-100 training episodes' steps over 3 seeds, a
# failed episode counting 2 K_max; minimised by Optuna's TPE sampler (hydra-optuna-sweeper, in
# the `tune` extra: pip install "mddpg[tune]").
#   mddpg-train -m exp=tune_exploration                       # 30 trials, the default config
#   mddpg-train -m exp=tune_exploration hydra.sweeper.n_trials=60 variant=robot_fuzzy
# The best values are in <sweep dir>/optimization_results.yaml. Check them on held-out seeds
# (e.g. seed=100 seeds=20 with the values) before changing a default.
defaults:
  - override /hydra/sweeper: optuna

seeds: 3
objective: steps
train:
  progress: false
  figures: none
eval:
  episodes: 10
hydra:
  sweeper:
    direction: minimize
    study_name: tune_exploration
    n_trials: 30
    n_jobs: 1
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: 0
    params:
      exploration_rules.action_noise.b_sigma: tag(log, interval(0.0005, 0.05))
      exploration_rules.action_noise.b_mu: interval(0.005, 0.2)
      exploration_rules.param_noise.update_rate: tag(log, interval(0.002, 0.2))
      exploration_rules.param_noise.epsilon: tag(log, interval(0.001, 0.1))
