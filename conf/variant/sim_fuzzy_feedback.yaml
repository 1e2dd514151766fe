# @package _global_
# Fig. 8 / claim C2: fuzzy reward, both feedback strategies (the paper's MDDPG).
# dual_peg, the paper's simulation (Section V): 1000 episodes, 50 updates every 10 episodes.
defaults:
  - override /task: dual_peg
  - override /reward: fuzzy
  - override /exploration: feedback
