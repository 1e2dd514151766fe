# Dual peg-in-hole like the paper's robot platform (Section VI): Table II sizes, aluminium parts,
# axes 200 mm apart, the robot's limits (80 N, 5 Nm) and K_max = 65, a compliant mount (the
# paper: "part of the compliance is from the connectors and adapters"), 0.5 mm chamfers and the
# search-phase start. Train it with the robot's gains: `mddpg-train exp=robot_task` (which picks
# this task and rules/controller/paper_robot.yaml), or task=dual_peg_robot
# rules/controller@controller=paper_robot.
# Base frame at the bottom of the holes, Z up; lengths in mm, angles in deg, forces in N on the pegs.
name: dual_peg_robot
description: "Xu et al. 2019, Section VI (robot platform), Table II; compliance ours"
pegs:
  positions: [[-100.0, 0.0], [100.0, 0.0]]   # tip centres in the tool frame; axes 200 mm apart
  diameter: 29.96                            # Table II (one value for all pegs, or a list)
  length: 60.0                               # Table II
holes:
  diameter: 30.0                             # Table II
  depth: 100.0                               # Table II
  chamfer: 0.5                               # our choice: machined aluminium holes, 45 deg
  offsets: null                              # hole axes = peg axes at the nominal pose
tool_point_height: 60.0                      # O' (sensor) at the peg tops: our choice
contact:
  stiffness: 200.0                           # E, N/mm (Eq. 21)
  friction: 0.01                             # mu (Eq. 22)
  axial_stiffness: null                      # faces, chamfers, bottoms: as the walls
  mount:                                     # our choice (see below): the arm, sensor, adapters
    stiffness: {x: 50.0, y: 50.0, z: 30.0, rx: 20.0, ry: 20.0, rz: 20.0}   # N/mm, Nm/deg
    tol: {force: 0.1, moment: 0.005}         # N, Nm: below the sensor noise
    max_iter: 20
noise:
  sensor: {kind: additive, force: 0.5, moment: 0.02}   # Eq. 24, sigma_F (N), sigma_M (Nm): our choice
  action: {translation: 0.005, rotation: 0.002}        # mm, deg per step: our choice
  force_z_clip: null
episode:
  goal_depth: 40.0                           # Section V-B
  k_max: 65                                  # Section VI-B
  max_force: 80.0                            # N, the robot's safe limit (Section VI)
  max_moment: 5.0                            # Nm, idem
start:
  mode: search                               # Section VI-A: the robot's episodes start here
  xy: 0.1                                    # Px, Py ~ U(-0.1, 0.1) mm
  depth: [0.5, 2.0]                          # tips this far below the top face (mm)
  angles: [0.05, 0.05, 0.05]                 # Ox, Oy, Oz ~ U(-a, a) deg
  min_force: 1.0                             # "contact detected": max |F_i| >= 1 N (noise-free)
  max_tries: 100                             # rounds of redrawing rejected poses
  pose: null                                 # for mode exact: [Px, Py, Pz, Ox, Oy, Oz]
  robustness:                                # Section VI-B: after the search phase...
    depth: 0.1                               # ...coaxial, tips 0.1 mm in (our choice), then
    rotate_z: 1.0                            # rotate 1.0 deg about base Z
    shift_y: 0.1                             # shift 0.1 mm along Y
    after: search                            # the paper's literal protocol
    pivot: null                              # [x, y] base frame (mm) to rotate about; null: O'
  search:                                    # Section VI-A, start.mode search (and after: search)
    height: 0.5                              # tips start this far above the top faces (mm)
    xy: 0.1                                  # approach position error U(-xy, xy) mm
    angles: [0.05, 0.05, 0.05]               # approach orientation error, deg
    step: 0.06                               # descent per step (mm), Section VI-A
    noise: [0.005, 0.005, 0.005, 0.002, 0.002, 0.002]   # constant per search (mm, deg): our choice
    force_range: [1.0, 50.0]                 # stop at max |F| >= 1 N; keep if <= 50 N: our choice
    max_steps: 200
bounds:                                      # normalisation of [P, O, F, M] to [-1, 1]
  low:  [-2.0, -2.0, 115.0, -2.0, -2.0, -2.0, -100.0, -100.0, -100.0, -10.0, -10.0, -10.0]
  high: [ 2.0,  2.0, 165.0,  2.0,  2.0,  2.0,  100.0,  100.0,  100.0,  10.0,  10.0,  10.0]
