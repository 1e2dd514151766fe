# @package _global_
# exp=transfer: dual_peg with 0.5 mm chamfered holes (the paper's holes have none), 300 episodes.
defaults:
  - override /task: dual_peg

task:
  holes:
    chamfer: 0.5
train:
  episodes: 300
