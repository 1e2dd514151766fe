# P force controller as in the authors' published simulation code (facts.md section 3).
# The code orders its action rotations first; here the entries are in Eq. 2 order (translations,
# then rotations) and in this project's sign convention (force on the pegs, Z up), so the code's
# F_ref_z = -100 N becomes +100 N.
kp:
  x: 0.0008       # code: x/y translation gain
  y: 0.0008
  z: 0.015        # code: z translation gain
  rx: 0.001       # code: rotation gain
  ry: 0.001
  rz: 0.001
f_ref:
  x: 0.0
  y: 0.0
  z: 100.0
  rx: 0.0
  ry: 0.0
  rz: 0.0
b: 0.2            # the code uses the paper's b
step_limit:
  translation: 3.0   # mm
  rotation: 0.5      # deg

# How the policy's output a is composed (see paper_sim.yaml): the code uses Eq. 7.
mode: multiplicative
residual_scale:   # c: mm and deg per unit of a; unused by multiplicative. Our choice (b = 0.2):
  x: 0.25         # +-0.05 mm per step
  y: 0.25
  z: 7.5          # +-1.5 mm = the free descent Kp_z F_ref: stop it or double it
  rx: 0.5         # +-0.1 deg per step
  ry: 0.5
  rz: 0.5
