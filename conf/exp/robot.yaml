# @package _global_
# The paper's real-robot settings (Section VI-B) on the simulator: the robot's P controller gains,
# 50 updates after every episode, about 200 episodes. `mddpg-train exp=robot`
defaults:
  - override /rules/controller@controller: paper_robot

train:
  episodes: 200
  updates_every: 1
  updates: 50
