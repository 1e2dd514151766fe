# @package _global_
# Every figure of the paper's results (exp=fig7, fig8, fig10, fig11, fig12) as one multirun: each
# variant once (fig8 shares sim_fuzzy_ou and sim_fuzzy_param with fig7; fig11 and fig12 share
# robot_fuzzy with fig10), 20 seeds each, then one report with the claims table:
#   mddpg-train -m exp=paper [seeds=N]
#   mddpg-report runs=[multirun/train/<time>]
# The longest jobs (the robot-like variants, ~2x a simulated one) first, so that the two
# workers finish together.
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: robot_time,robot_time_force,robot_fuzzy,robot_fuzzy_ou,robot_fuzzy_residual,sim_fuzzy_ou,sim_time_force_ou,sim_fuzzy_param,sim_time_force_param,sim_fuzzy_none,sim_fuzzy_feedback_ou,sim_fuzzy_feedback_param,sim_fuzzy_feedback
