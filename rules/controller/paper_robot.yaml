# P force controller for the paper's real robot (Section VI-B). Same schema and sign convention as
# paper_sim.yaml (base frame Z up, force and moment acting on the pegs).
kp:               # Section VI-B: [0.002, 0.002, 0.015, 0.01, 0.01, 0.01]; mm/N and deg/Nm
  x: 0.002
  y: 0.002
  z: 0.015
  rx: 0.01
  ry: 0.01
  rz: 0.01
f_ref:            # not given in the paper; the authors' robot code uses |Fz_ref| = 70 N
  x: 0.0
  y: 0.0
  z: 70.0         # N
  rx: 0.0
  ry: 0.0
  rz: 0.0
b: 0.2            # Section VI-B
step_limit:       # our choice: small motions on real hardware
  translation: 1.5   # mm
  rotation: 0.2      # deg
