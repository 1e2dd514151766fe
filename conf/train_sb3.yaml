# mddpg-train-sb3: Stable-Baselines3 TD3 or SAC on exactly what mddpg-train trains on: the same
# task, P controller and action composition (controller.mode), reward, episode seeds, budget in
# episodes and update schedule; the same run folder (metrics.csv, eval_*), so mddpg-report shows
# it as a row beside MDDPG. Needs the bench extra: pip install "mddpg[bench]".
#   mddpg-train-sb3                                    # TD3, dual peg, fuzzy reward, 1000 episodes
#   mddpg-train-sb3 sb3.algo=sac controller.mode=residual seed=3
#   mddpg-train-sb3 -m sb3.algo=td3,sac seed=0,1,2     # a sweep, into multirun/train_sb3/<time>/<n>/
# Every group and key of conf/train.yaml applies (task=, reward=, rules/...@...=, exp=, train.*,
# eval.*). Unused here: agent.batch_norm, agent.critic_lr, agent.critic_l2, exploration and
# exploration_rules (SB3 explores its own way: see sb3.td3, sb3.sac); resume (not resumable).
defaults:
  - train
  - _self_

sb3:
  algo: td3                  # td3 | sac
  # defaults: the same as mddpg-train's agent where SB3 has the setting
  actor_hidden: ${agent.actor_hidden}
  critic_hidden: null        # null: the agent's critic widths, [state + action branch, *critic_hidden]
                             # ([128, 64]; SB3's critic is dense on concat(state, action))
  learning_rate: ${agent.actor_lr}   # SB3 has one rate for every network
  batch_size: ${agent.batch_size}
  buffer_size: ${agent.replay_size}
  tau: ${agent.tau}
  gamma: ${agent.gamma}      # the reward's failure penalty (auto) follows agent.gamma, as in mddpg-train
  td3:                       # SB3's defaults, and Gaussian exploration noise (SB3 has none by default)
    action_noise: 0.1        # std of the exploration noise, as a fraction of b (SB3 acts in [-1, 1])
    policy_delay: 2
    target_policy_noise: 0.2
    target_noise_clip: 0.5
  sac:                       # SB3's defaults
    ent_coef: auto           # auto | auto_<initial value> | a number > 0
    target_entropy: auto     # auto (-6, minus the action dimension) | a number

hydra:
  run:
    dir: ${mddpg_new_dir:outputs/train_sb3/${now:%Y-%m-%d_%H-%M-%S-%f}}
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},${hydra.mode}}  # refuses a run's folder
  callbacks:                 # a -m sweep into a folder holding one, or with a swept key of
    sweep_guard:             # no values, is refused before anything is written
      _target_: mddpg.sweep_guard.SweepGuard
      check_job: mddpg.baselines.sb3.check_new_sb3_job   # each swept value checked first
  sweep:
    dir: multirun/train_sb3/${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra.job.num}
