# The fuzzy reward exactly as in the authors' published code (facts.md section 3): min as the AND
# operator, the code's universes (100 N, 5 Nm, 100 mm, 3 mm), the tables as published (including
# the 0.707 cells that were probably meant to be 0.354), first-layer outputs divided by 4 (in
# [0.0625, 1], larger is worse) and the second layer's divided by -3 (in [-1, -0.11]).
# The first-layer singletons are the code's geometric series 4 * 2^(-k/2): 4, 2.828.., 2, 1.414..,
# 1, 0.7071.., 0.5, 0.25 (facts.md rounds them to 2.83, 1.41, 0.707); the second layer's are the
# published two-digit values.
description: MDDPG fuzzy reward as in the authors' code (min AND, tables as published)
output: reward
variables:
  force:                       # max |F| over x, y, z
    unit: N
    universe: [0, 100]
    terms:                     # smallest level stays 1 up to max/4 and reaches 0 at max/2 (code)
      VG: {left_shoulder: [25, 50]}
      G: [0, 25, 50]
      N: [25, 50, 75]
      B: [50, 75, 100]
      VB: {right_shoulder: [75, 100]}
  moment:                      # max |M| over x, y, z
    unit: Nm
    universe: [0, 5]
    terms:
      VG: {left_shoulder: [1.25, 2.5]}
      G: [0, 1.25, 2.5]
      N: [1.25, 2.5, 3.75]
      B: [2.5, 3.75, 5]
      VB: {right_shoulder: [3.75, 5]}
  depth:                       # insertion depth below the holes' top face
    unit: mm
    universe: [0, 100]
    terms:                     # shallow is bad
      VB: {left_shoulder: [0, 25]}
      B: [0, 25, 50]
      N: [25, 50, 75]
      G: [50, 75, 100]
      VG: {right_shoulder: [75, 100]}
  dz:                          # executed z translation toward the goal in this step
    unit: mm
    universe: [0, 3]
    terms:                     # small steps are bad
      VB: {left_shoulder: [0, 0.75]}
      B: [0, 0.75, 1.5]
      N: [0.75, 1.5, 2.25]
      G: [1.5, 2.25, 3]
      VG: {right_shoulder: [2.25, 3]}
  force_moment:                # output of the force-moment set (larger is worse)
    unit: "-"
    universe: [0, 1]
    terms: {even: [VG, G, N, B, VB], shoulders: false}
  translation_depth:           # output of the translation-depth set (larger is worse)
    unit: "-"
    universe: [0, 1]
    terms: {even: [VG, G, N, B, VB], shoulders: false}
sets:
  force_moment:                # Fig. 4(b)
    and: min
    divide_by: 4
    grid:
      rows: moment
      row_terms: [VB, B, N, G, VG]          # largest moment first
      cols: force
      col_terms: [VB, B, N, G, VG]          # largest force first
      values:
        - [4,                  4,                  2.8284271247461903, 2,                  1.4142135623730951]
        - [4,                  2.8284271247461903, 2.8284271247461903, 2,                  1.4142135623730951]
        - [2,                  1.4142135623730951, 1,                  0.7071067811865476, 0.5]
        - [1,                  0.7071067811865476, 0.5,                0.7071067811865476, 0.7071067811865476]
        - [0.7071067811865476, 0.7071067811865476, 0.7071067811865476, 0.25,               0.25]
  translation_depth:           # Fig. 4(a)
    and: min
    divide_by: 4
    grid:
      rows: depth                           # shallow first
      cols: dz                              # small first
      values:
        - [4,                  4,                  2,                  1,                  0.7071067811865476]
        - [2.8284271247461903, 2,                  1.4142135623730951, 1.4142135623730951, 0.5]
        - [2,                  1.4142135623730951, 1,                  0.5,                0.7071067811865476]
        - [0.7071067811865476, 0.5,                0.5,                0.7071067811865476, 0.25]
        - [0.7071067811865476, 0.7071067811865476, 0.7071067811865476, 0.25,               0.25]
  reward:                      # Fig. 4(c), the second layer
    and: min
    divide_by: -3
    grid:
      rows: force_moment                    # low (good) to high (bad)
      cols: translation_depth               # low (good) to high (bad)
      values:
        - [0.33, 0.48, 0.69, 1,    1.44]
        - [0.33, 0.48, 1,    1,    1.44]
        - [0.48, 0.69, 1,    1.44, 2.07]
        - [0.48, 0.69, 1.44, 2.07, 3]
        - [0.69, 1,    1.44, 2.07, 3]
