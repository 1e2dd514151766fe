# @package _global_
# exp=transfer: quad_peg, the paper's simulation schedule, 300 episodes (from scratch or init_from=).
defaults:
  - override /task: quad_peg

train:
  episodes: 300
