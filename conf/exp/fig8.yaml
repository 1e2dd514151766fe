# @package _global_
# Fig. 8, claim C2: feedback exploration (action space, parameter space, both) at least matches
# its plain counterpart and the no-noise baseline; fuzzy reward throughout.
#   mddpg-train -m exp=fig8 [seeds=N]       # 6 variants x 20 seeds
# Task: dual_peg, the paper's simulation, where Fig. 8 was made (the exploration strategies
# differ in how fast they converge there; their final policies are all near 17 steps).
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: sim_fuzzy_none,sim_fuzzy_ou,sim_fuzzy_feedback_ou,sim_fuzzy_param,sim_fuzzy_feedback_param,sim_fuzzy_feedback
