# @package _global_
# Transfer, the paper's future work ("the learned policies applied to new assembly tasks still
# require retraining"): train other task variants from scratch and from a dual_peg policy.
#   mddpg-train seeds=20                                        # the source: dual_peg, 20 seeds
#   mddpg-train -m exp=transfer init_from=null,outputs/train/<time>/seed_0
#   mddpg-report runs=[multirun/train/<time>]    # episodes to threshold, final performance
# Each variant (conf/variant/transfer_*.yaml): three pegs, four pegs, chamfered holes and the
# robot-like task, 300 episodes of the simulation schedule; init_from=null is from scratch.
seeds: 20
train:
  figures: first           # PNGs in the first seed's folder only (mddpg-report draws its own)
  parallel_exact: false    # the faster stacked update (its float32 rounding differs from a
                           # seed's single run; no curve statistic differs: docs/parallel.md)
hydra:
  sweeper:
    params:
      variant: transfer_triple_peg,transfer_quad_peg,transfer_chamfered,transfer_robot
