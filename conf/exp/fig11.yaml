# @package _global_
# Fig. 11, claim C3: the trained policy succeeds in all of 50 tests from the training's start
# condition (search-phase starts), in fewer steps and with lower contact forces and moments than
# the P controller alone (eval_summary.csv: policies mddpg and p_controller, same starts).
#   mddpg-train -m exp=fig11 [seeds=N]      # 1 variant x 20 seeds
# Task: dual_peg_robot (Fig. 11 is a robot result; see exp=fig10 for why not dual_peg).
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: robot_fuzzy
