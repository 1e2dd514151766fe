# Quad peg-in-hole: four Table II pegs at the corners of a 200 mm square.
# Base frame at the bottom of the holes, Z up; lengths in mm, angles in deg, forces in N on the pegs.
name: quad_peg
description: "four Table II pegs on a 200 mm square"
pegs:
  positions: [[-100.0, -100.0], [100.0, -100.0], [100.0, 100.0], [-100.0, 100.0]]
  diameter: 29.96                            # Table II (one value for all pegs, or a list)
  length: 60.0                               # Table II
holes:
  diameter: 30.0                             # Table II
  depth: 100.0                               # Table II
  chamfer: 0.0                               # the paper's holes have none
  offsets: null                              # hole axes = peg axes at the nominal pose
tool_point_height: 60.0                      # O' (sensor) at the peg tops: our choice
contact:
  stiffness: 200.0                           # E, N/mm (Eq. 21)
  friction: 0.01                             # mu (Eq. 22)
noise:
  sensor: {kind: additive, force: 0.5, moment: 0.02}   # Eq. 24, sigma_F (N), sigma_M (Nm): our choice
  action: {translation: 0.005, rotation: 0.002}        # mm, deg per step: our choice
  force_z_clip: null
episode:
  goal_depth: 40.0                           # Section V-B
  k_max: 50                                  # Section V-B
  max_force: 150.0                           # N; the paper's simulation gives none: our choice
  max_moment: 15.0                           # Nm; idem (the robot used 80 N and 5 Nm)
start:
  mode: random                               # random | robustness | exact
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
    after: coaxial                           # from the coaxial pose (our sim choice) | search (the paper)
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
