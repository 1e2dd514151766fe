# @package _global_
# The robot-like task of issue 8 with the robot's gains: the platform of Section VI in simulation
# (conf/task/dual_peg_robot.yaml). Choose the action composition on the command line:
#   mddpg-train exp=robot_task controller.mode=residual
#   mddpg-eval run=<run> start=robustness
#   mddpg-plot-episode task=dual_peg_robot start=robustness run=<run>   # Fig. 12's traces
defaults:
  - override /task: dual_peg_robot
  - override /rules/controller@controller: paper_robot
