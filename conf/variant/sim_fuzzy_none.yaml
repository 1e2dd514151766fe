# @package _global_
# Fig. 8 baseline (claim C2): fuzzy reward, no exploration noise.
# dual_peg, the paper's simulation (Section V): 1000 episodes, 50 updates every 10 episodes.
defaults:
  - override /task: dual_peg
  - override /reward: fuzzy
  - override /exploration: none
