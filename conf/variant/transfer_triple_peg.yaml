# @package _global_
# exp=transfer: triple_peg, the paper's simulation schedule, 300 episodes (from scratch or init_from=).
defaults:
  - override /task: triple_peg

train:
  episodes: 300
