# @package _global_
# Fig. 8 (a, b): fuzzy reward, feedback parameter noise (Eqs. 15-20).
# dual_peg, the paper's simulation (Section V): 1000 episodes, 50 updates every 10 episodes.
defaults:
  - override /task: dual_peg
  - override /reward: fuzzy
  - override /exploration: feedback_param
