# mddpg-virtual-robot: the robot protocol (docs/robot_protocol.md) on 127.0.0.1, moving the
# simulator of a task; mirrors mddpg/robot/rapid/MddpgServer.mod.
#   mddpg-virtual-robot                                  # dual_peg, port 50007, 1.1 s per step
#   mddpg-virtual-robot task=dual_peg_robot port=50010 latency=0
#   mddpg-virtual-robot latency=1.1 time_scale=0.01      # the paper's step time, 100x faster
#   mddpg-virtual-robot faults.drop_reply.p=0.05 faults.delay.at=[3] faults.delay.seconds=5
# Nothing is written to disk.
defaults:
  - task: dual_peg
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled
  - _self_

host: 127.0.0.1            # the loopback interface only (anything else is refused)
port: 50007                # 0: any free port (printed on the first line)
latency: 1.1               # s per motion request (MOVE, HOME, RESET): the paper's step time
time_scale: 1.0            # multiplies latency (0.01: the same schedule 100x faster)
seed: 0                    # the simulator's noise and the HOME approach error
watchdog: 10.0             # s without a byte from the PC: stop, drop the connection
limits:                    # per MOVE, each axis (larger: ERR LIMIT)
  translation: 2.0         # mm (above paper_robot's step limit of 1.5 mm)
  rotation: 0.5            # deg
home:                      # HOME: pegs coaxial, tips `height` mm above the top faces
  height: null             # null: the task's start.search.height (else 0.5)
  error: true              # plus the task's approach error (start.search.xy, .angles)
duration: null             # s to serve; null: until Ctrl-C
log_requests: false        # one line per request and reply on stdout

# Fault injection (tests): each fires with probability p per request and at the request
# numbers `at` (1-based, counting requests of `verbs`; null: every verb but HELLO, GET and
# MOVE for the force faults). All draws from `seed`.
faults:
  seed: 0
  drop_request: {p: 0.0, at: [], verbs: null}    # lost on the way in: not executed, no reply
  drop_reply: {p: 0.0, at: [], verbs: null}      # executed, no reply
  delay: {p: 0.0, at: [], verbs: null, seconds: 1.0}   # executed, reply `seconds` late (not scaled)
  truncate: {p: 0.0, at: [], verbs: null}        # the reply's first line cut short
  garbage: {p: 0.0, at: [], verbs: null, bytes: 16, newline: true}   # random bytes first
  nan_force: {p: 0.0, at: [], verbs: null}       # the reported force/moment is nan
  spike_force: {p: 0.0, at: [], verbs: null, newtons: 500.0}   # added to the reported Fz
  disconnect: {p: 0.0, at: [], verbs: null, when: before}      # closed before/after executing

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: .
