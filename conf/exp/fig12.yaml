# @package _global_
# Fig. 12, claim C4: from the paper's robustness start (after the search, 1.0 deg about base Z
# and 0.1 mm along Y) the P controller fails and the trained policy succeeds
# (eval_robustness_*.csv), for both action compositions of issue 8 (Eq. 7 and residual).
#   mddpg-train -m exp=fig12 [seeds=N]      # 2 variants x 20 seeds
# Task: dual_peg_robot: on the rigid dual_peg every policy breaks the force limit at the first
# step from this start (issue 8), so the claim cannot be tested there.
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: robot_fuzzy,robot_fuzzy_residual
