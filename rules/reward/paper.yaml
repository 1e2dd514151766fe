# The paper's fuzzy reward r2 (Section III, Fig. 3 and 4, Eq. 10): two first-layer sets
# (translation-depth, force-moment) feed a second-layer set; 5 levels per input (VB very bad,
# B bad, N normal, G good, VG very good); 25 rules per set, 75 in all; product of memberships
# (Eq. 10) and the weighted average of singleton consequents.
#
# Where the numbers come from:
# - consequents: the authors' code (facts.md section 3), its geometric series 4 * 2^(-k/2), with
#   the eight cells that the code wrote as 0.707 instead of 0.354 corrected (marked "corrected");
# - signs and scales: the paper says the first-layer outputs and the final reward lie in [-1, 0),
#   so the first layer divides by -4 (-> [-1, -0.0625]) and the second by -3 (-> [-1, -0.11]);
# - universes: sized for this project's simulation of the paper (conf/task/dual_peg.yaml): depth to
#   the 40 mm goal; dz up to the largest executed step, Kp_z * F_ref_z * (1 + b) = 0.02 * 100 * 1.2
#   = 2.4 mm; force and moment up to the authors' 100 N and 5 Nm (inputs beyond are clamped);
# - memberships: five triangles with equally spaced peaks, the end ones shoulders (as in the code,
#   but without the code's wider smallest force/moment level).
# Override any number from the command line, e.g.
#   mddpg-plot-rules rules.sets.force_moment.grid.values.4.3=0.5 rules.sets.reward.and=min
description: MDDPG fuzzy reward, paper structure, product AND, corrected tables
output: reward
variables:
  depth:                       # insertion depth below the holes' top face
    unit: mm
    universe: [0, 40]
    terms:                     # shallow is bad
      VB: {left_shoulder: [0, 10]}
      B: [0, 10, 20]
      N: [10, 20, 30]
      G: [20, 30, 40]
      VG: {right_shoulder: [30, 40]}
  dz:                          # executed z translation toward the goal in this step
    unit: mm
    universe: [0, 2.4]
    terms:                     # small steps are bad
      VB: {left_shoulder: [0, 0.6]}
      B: [0, 0.6, 1.2]
      N: [0.6, 1.2, 1.8]
      G: [1.2, 1.8, 2.4]
      VG: {right_shoulder: [1.8, 2.4]}
  force:                       # max |F| over x, y, z
    unit: N
    universe: [0, 100]
    terms:                     # large is bad
      VG: {left_shoulder: [0, 25]}
      G: [0, 25, 50]
      N: [25, 50, 75]
      B: [50, 75, 100]
      VB: {right_shoulder: [75, 100]}
  moment:                      # max |M| over x, y, z
    unit: Nm
    universe: [0, 5]
    terms:
      VG: {left_shoulder: [0, 1.25]}
      G: [0, 1.25, 2.5]
      N: [1.25, 2.5, 3.75]
      B: [2.5, 3.75, 5]
      VB: {right_shoulder: [3.75, 5]}
  translation_depth:           # output of the translation-depth set, in [-1, 0)
    unit: "-"
    universe: [-1, 0]
    terms: {even: [VB, B, N, G, VG], shoulders: true}
  force_moment:                # output of the force-moment set, in [-1, 0)
    unit: "-"
    universe: [-1, 0]
    terms: {even: [VB, B, N, G, VG], shoulders: true}
sets:
  translation_depth:           # Fig. 4(a)
    and: product
    divide_by: -4
    grid:
      rows: depth              # shallow (VB) to deep (VG)
      cols: dz                 # small (VB) to large (VG)
      values:                  #  dz: VB    B      N      G      VG
        - [4,     4,     2,     1,     0.7071]                    # depth VB
        - [2.828, 2,     1.414, 1.414, 0.5]                       # depth B
        - [2,     1.414, 1,     0.5,   0.3536]                    # depth N  (corrected (3,5))
        - [0.7071, 0.5,  0.5,   0.3536, 0.25]                     # depth G  (corrected (4,4))
        - [0.3536, 0.3536, 0.3536, 0.25, 0.25]                    # depth VG (corrected (5,1-3))
  force_moment:                # Fig. 4(b)
    and: product
    divide_by: -4
    grid:
      rows: moment
      row_terms: [VB, B, N, G, VG]     # largest moment first
      cols: force
      col_terms: [VB, B, N, G, VG]     # largest force first
      values:                  # force: VB    B      N      G      VG
        - [4,     4,     2.828, 2,     1.414]                     # moment VB
        - [4,     2.828, 2.828, 2,     1.414]                     # moment B
        - [2,     1.414, 1,     0.7071, 0.5]                      # moment N
        - [1,     0.7071, 0.5,  0.3536, 0.3536]                   # moment G  (corrected (4,4-5))
        - [0.7071, 0.7071, 0.3536, 0.25, 0.25]                    # moment VG (corrected (5,3))
  reward:                      # Fig. 4(c): the second layer; its output is r2 in [-1, -0.11]
    and: product
    divide_by: -3
    grid:
      rows: force_moment
      row_terms: [VG, G, N, B, VB]     # small penalty first
      cols: translation_depth
      col_terms: [VG, G, N, B, VB]
      values:                  # translation-depth: VG   G     N     B     VB
        - [0.33, 0.48, 0.69, 1,    1.44]                          # force-moment VG
        - [0.33, 0.48, 1,    1,    1.44]                          # force-moment G
        - [0.48, 0.69, 1,    1.44, 2.07]                          # force-moment N
        - [0.48, 0.69, 1.44, 2.07, 3]                             # force-moment B
        - [0.69, 1,    1.44, 2.07, 3]                             # force-moment VB
