# @package _global_
# Episodes on a robot over TCP/IP (docs/robot_protocol.md; README "On a real robot"): the RAPID
# server mddpg/robot/rapid/MddpgServer.mod on an ABB controller, or mddpg-virtual-robot.
#   mddpg-virtual-robot task=dual_peg_robot port=50010 latency=0 &      # a robot to try it on
#   mddpg-train env=robot exp=robot_task robot.port=50010
#   mddpg-eval env=robot run=<run folder> robot.port=50010 [start=robustness]
# With the robot's schedule (facts.md: 50 updates per episode, about 200 episodes), the updates
# in a learner thread beside the collection, and a checkpoint (with the replay) after every
# episode: resume=<run> continues after a fault, a power cut or Ctrl-C.
env:
  kind: robot
robot:
  host: 127.0.0.1
  port: 50007
  connect_timeout: 5.0       # s
  timeout: 5.0               # s: reply of HELLO, PING, GET, STOP
  move_timeout: 20.0         # s: reply of MOVE and HOME, the motion included (paper: ~1.1 s)
  retries: 2                 # resends of idempotent requests (a MOVE is never resent blindly)
  retry_delay: 0.5           # s
  heartbeat: 1.0             # s idle before a PING (keeps the robot's watchdog quiet)
  move_tolerance: [0.03, 0.01]   # mm, deg: was a MOVE whose reply was lost executed?
  resend_unexecuted: true
  start: search              # search (Section VI-A) | robustness (Section VI-B, Fig. 12)
  safety:                    # mddpg/robot/safety.py; every motion and every reading
    max_force: null          # N; null: the task's episode.max_force (80 N on dual_peg_robot)
    max_moment: null         # Nm; null: the task's episode.max_moment (5 Nm)
    step_limit: {x: 1.5, y: 1.5, z: 1.5, rx: 0.2, ry: 0.2, rz: 0.5}    # mm, deg per step; at
                             # least the controller's step_limit (paper_robot: 1.5 mm, 0.2 deg)
    workspace: {x: 3.0, y: 3.0, z_below: 45.0, z_above: 5.0, rx: 2.0, ry: 2.0, rz: 3.0}
    workspace_tolerance: [0.03, 0.01]  # mm, deg: a reading this far past a face (the robot's
                             # execution error after a motion cut to the face) is inside
    stiffness: {x: 50.0, y: 50.0, z: 30.0, rx: 20.0, ry: 20.0, rz: 20.0}  # N/mm, Nm/deg: the
                             # first estimate (the mount of dual_peg_robot); it adapts upwards
    predict_margin: 1.0      # refuse a move predicted beyond margin x limit
    retreat: 3.0             # mm back along +Z after a stop
train:
  episodes: 200
  updates_every: 1
  updates: 50
  async_updates: true
  checkpoint_every: 1
eval:
  start: search
