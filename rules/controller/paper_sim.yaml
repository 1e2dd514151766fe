# P force controller for the paper's simulation (Section V-B).
#
#   a_e   = Kp * (F - F_ref)          Eq. 6, elementwise
#   a_bar = a_e * a + a_e             Eq. 7, a = the policy's output in [-b, b]^6
#
# Axes follow Eq. 2: translations x, y, z (mm), then rotations about x, y, z (deg).
# Sign convention of this project: base frame at the bottom of the holes, Z up; F and M are the
# contact force (N) and moment about the tool point O' (Nm) acting ON the pegs. Pushing down into a
# hole gives Fz > 0, so a positive F_ref_z makes the free peg descend (a_e_z = -Kp_z * F_ref_z).
kp:               # Section V-B: [0.003, 0.003, 0.02, 0.01, 0.01, 0.01]; mm/N and deg/Nm
  x: 0.003
  y: 0.003
  z: 0.02
  rx: 0.01
  ry: 0.01
  rz: 0.01
f_ref:            # not given in the paper; the authors' code uses |Fz_ref| = 100 N in simulation
  x: 0.0
  y: 0.0
  z: 100.0        # N (the code's -100 N in its own sign convention)
  rx: 0.0
  ry: 0.0
  rz: 0.0
b: 0.2            # bound of the policy's revision, a in [-b, b] (Section V-B)
step_limit:       # safety clamp on the executed motion per step (|a_bar| <= limit); our choice
  translation: 3.0   # mm
  rotation: 0.5      # deg
