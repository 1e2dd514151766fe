# @package _global_
# Fig. 8 (c, d): fuzzy reward, feedback OU action noise (Eqs. 11-14).
# dual_peg, the paper's simulation (Section V): 1000 episodes, 50 updates every 10 episodes.
defaults:
  - override /task: dual_peg
  - override /reward: fuzzy
  - override /exploration: feedback_ou
