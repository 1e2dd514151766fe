# @package _global_
# Fig. 10, the robot's learning curves: (a) the two accurate rewards, time only and time and
# force; (b) the fuzzy reward against them; (c, d) feedback exploration against plain OU noise.
#   mddpg-train -m exp=fig10 [seeds=N]      # 4 variants x 20 seeds
# Task: dual_peg_robot with the robot's gains and schedule (conf/variant/robot_*.yaml): Fig. 10
# comes from the robot, and on dual_peg every variant ends near 17 steps, so the rewards cannot
# be told apart there; from search-phase starts the P controller needs ~38 steps here, which
# leaves room for a better policy.
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: robot_time,robot_time_force,robot_fuzzy,robot_fuzzy_ou
