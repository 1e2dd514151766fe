# @package _global_
# Figs. 10-12: MDDPG (fuzzy reward, feedback exploration), Eq. 7 composition.
# dual_peg_robot, the platform of Section VI in simulation (compliant mount, search-phase starts;
# conf/task/dual_peg_robot.yaml) with the robot's gains and schedule (facts.md: 50 updates per
# episode, about 200 episodes). Evaluated from search-phase starts (Fig. 11) and from the
# paper's robustness start (Fig. 12: eval_robustness_* files).
defaults:
  - override /task: dual_peg_robot
  - override /rules/controller@controller: paper_robot
  - override /reward: fuzzy
  - override /exploration: feedback

train:
  episodes: 200
  updates_every: 1
  updates: 50
eval:
  start: search
  extra_starts: [robustness]
