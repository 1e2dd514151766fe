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
b: 0.2            # bound of the policy's revision, a in [-b, b] (Section V-B); < 1 (multiplicative)
step_limit:       # safety clamp on the executed motion per step (|a_bar| <= limit); our choice
  translation: 3.0   # mm
  rotation: 0.5      # deg

# How the policy's output a is composed with the P controller (then clamped by step_limit):
#   multiplicative   a_bar = a_e * a + a_e     Eq. 7, the paper (default)
#   residual         a_bar = a_e + c * a       ours (residual RL), c = residual_scale
#   direct           a_bar = c * a             ours; kp, f_ref only give info["expert_action"]
# e.g. mddpg-train controller.mode=residual controller.residual_scale.z=5
mode: multiplicative
residual_scale:   # c: mm (x, y, z) and deg (rx, ry, rz) per unit of a; unused by multiplicative
  # our choice, so that b * c (b = 0.2) is a useful correction per step on dual_peg:
  x: 0.25         # +-0.05 mm: the robustness start's 0.1 mm Y shift in two steps; 5x the P
  y: 0.25         # controller's 90th-percentile lateral step here (0.01 mm), 2.5x the 0.02 mm
                  # radial clearance
  z: 10.0         # +-2 mm = the free descent Kp_z F_ref: the policy can stop it or double it
  rx: 0.5         # +-0.1 deg: the start's +-0.05 deg tilt in one step and the robustness
  ry: 0.5         # start's 1.0 deg about Z in ten steps (K_max = 50); the P controller's
  rz: 0.5         # 90th-percentile rotation step here is 0.005 deg
