# @package _global_
# Fig. 7 (c, d): the accurate time-and-force reward, plain parameter noise.
# dual_peg, the paper's simulation (Section V): 1000 episodes, 50 updates every 10 episodes.
defaults:
  - override /task: dual_peg
  - override /reward: time_force
  - override /exploration: param
