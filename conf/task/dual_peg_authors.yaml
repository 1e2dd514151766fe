# Dual peg-in-hole with the values of the authors' published simulation code (facts.md section 3).
# Base frame at the bottom of the holes, Z up; lengths in mm, angles in deg, forces in N on the pegs.
name: dual_peg_authors
description: "the authors' published simulator values (facts.md section 3)"
pegs:
  positions: [[-100.0, 0.0], [100.0, 0.0]]   # tip centres in the tool frame; axes 200 mm apart
  diameter: 29.9                             # code: 0.1 mm diametral clearance
  length: 100.0                              # code
holes:
  diameter: 30.0                             # Table II
  depth: 100.0                               # Table II
  chamfer: 0.0                               # the paper's holes have none
  offsets: null                              # hole axes = peg axes at the nominal pose
tool_point_height: 100.0                     # O' at the peg tops: our choice
contact:
  stiffness: 100.0                           # code, N/mm
  friction: 0.05                             # code
noise:
  sensor: {kind: multiplicative, force: 0.1, moment: 0.1}   # code: 10 % on all six channels
  action: {translation: 0.005, rotation: 0.002}        # mm, deg per step: our choice
  force_z_clip: [0.0, 100.0]                 # code clips Fz to [-100, 0] (its signs)
episode:
  goal_depth: 50.0                           # code
  k_max: 50                                  # Section V-B
  max_force: 100.0                           # code
  max_moment: 30.0                           # code
start:
  mode: random                               # random | robustness | exact
  xy: 0.1                                    # code: U(-0.1, 0.1) mm
  depth: [0.5, 2.0]                          # tips this far below the top face (mm); our choice:
                                             # the code starts 3 mm above and descends to contact
  angles: [0.1, 0.1, 0.1]                    # code: U(-0.1, 0.1) on each axis
  min_force: 1.0                             # "contact detected": max |F_i| >= 1 N (noise-free)
  max_tries: 100                             # rounds of redrawing rejected poses
  pose: null                                 # for mode exact: [Px, Py, Pz, Ox, Oy, Oz]
  robustness:                                # Section VI-B: after the search phase...
    depth: 1.0                               # ...coaxial, tips 1 mm in (our choice: with the
                                             # code's Fz clip at F_ref the P controller stalls
                                             # there, as in the paper), then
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
  low:  [-2.0, -2.0, 145.0, -2.0, -2.0, -2.0, -100.0, -100.0, -100.0, -10.0, -10.0, -10.0]
  high: [ 2.0,  2.0, 205.0,  2.0,  2.0,  2.0,  100.0,  100.0,  100.0,  10.0,  10.0,  10.0]
