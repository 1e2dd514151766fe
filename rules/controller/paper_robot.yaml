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

# How the policy's output a is composed (see paper_sim.yaml): multiplicative (Eq. 7, the paper),
# residual (a_bar = a_e + c * a) or direct (a_bar = c * a); ours except Eq. 7.
mode: multiplicative
residual_scale:   # c: mm and deg per unit of a; unused by multiplicative. Our choice (b = 0.2),
                  # sized to the robustness start (0.1 mm along Y, 1.0 deg about Z) and tested
                  # on dual_peg_robot (README, "Robustness"):
  x: 0.1          # +-0.02 mm per step: the clearance, so noise on a cannot jam a peg
  y: 0.1
  z: 5.0          # +-1 mm, about the free descent Kp_z F_ref = 1.05 mm: stop it or double it
  rx: 0.05        # +-0.01 deg: a tilt of the 200 mm pair is a large moment; keep it small
  ry: 0.05
  rz: 0.5         # +-0.1 deg per step (within the 0.2 deg step limit): 1.0 deg in ten steps
