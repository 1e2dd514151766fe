# @package _global_
# exp=transfer: the robot-like task (dual_peg_robot, the robot's gains), the simulation schedule,
# 300 episodes, evaluated from search-phase starts and the robustness start.
defaults:
  - override /task: dual_peg_robot
  - override /rules/controller@controller: paper_robot

train:
  episodes: 300
eval:
  start: search
  extra_starts: [robustness]
