# @package _global_
# Fig. 7, claim C1: the fuzzy reward converges faster and to a better policy than the accurate
# time-and-force reward, under OU action noise and under parameter noise.
#   mddpg-train -m exp=fig7                 # 4 variants x 20 seeds (each variant one process,
#                                           # its seeds in lockstep: train.parallel_seeds)
#   mddpg-train -m exp=fig7 seeds=5         # fewer seeds
#   mddpg-report runs=[multirun/train/<time>]
# Task: dual_peg, the paper's simulation, where Fig. 7 was made. Its final policies all insert in
# about 17 steps, so the final-performance half of C1 can hardly separate the rewards here; the
# same comparison on the robot-like task is exp=fig10 (robot_time_force against robot_fuzzy).
# 20 seeds: 10 gave intervals too wide for a verdict on most comparisons (issue 9).
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: sim_fuzzy_ou,sim_time_force_ou,sim_fuzzy_param,sim_time_force_param
