# @package _global_
# Episodes in the simulator (mddpg/envs): the default.
env:
  kind: sim
