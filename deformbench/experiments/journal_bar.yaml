# The journal's Sec. VI-C (Aranda et al., IEEE Systems Journal 2022, Fig. 6): eight robots bend
# an elastic bar (Meshless Shape Matching, quadratic mode, 21 x 3 particles, 2 m x 0.2 m) into a
# state first reached "by hand". Four robots hold the bar's lower edge and four its upper edge,
# in counter-clockwise order around it. The desired shape team.shape.points is the team in
# that state: recorded by `PYTHONPATH=$PWD python tools/journal_bar_record.py` (which moves the
# robots along a scripted path that bends the bar's centre line into a 120-degree arc over 3 s
# and holds them 1 s, with this file's bar and dt, no noise; it prints these points and the bent
# bar's gamma_obj). The controller then starts from the straight bar with C the recorded shape,
# under U_gamma + U_0 + U_Hd (eqs. 12, 15, 21; U_theta and U_s off) and the perturbations of
# journal_sheet: noise on U, saturation and unequal gains.
description: "journal Sec. VI-C: eight robots bend an MSM bar into a shape recorded by bending it by hand"
seed: 0
duration: 6.0
simulator: kinematic
dt: 0.001
team:
  shape:                    # recorded by tools/journal_bar_record.py (bent bar: gamma_obj 0.1727 m^2)
    points: [[-0.8535, 0.3349], [-0.3260, -0.0484], [0.3260, -0.0484], [0.8535, 0.3349], [0.6917, 0.4524],
             [0.2642, 0.1418], [-0.2642, 0.1418], [-0.6917, 0.4524]]
  initial: {points: [[-0.9, -0.1], [-0.3, -0.1], [0.3, -0.1], [0.9, -0.1], [0.9, 0.1], [0.3, 0.1], [-0.3, 0.1], [-0.9, 0.1]]}
  max_speed: 0.2            # m/s, every robot
controller: {law: decoupled, gain: [1.0, 0.7, 1.3, 0.85, 1.15, 0.9, 0.75, 1.2]}
object: {model: msm, kind: bar, length: 2.0, width: 0.2, vertices: 21, rows: 3, alpha: 0.05, beta: 0.5,
         mode: quadratic, drag: 5.0}
phases:
  - {strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 0.0, alpha_s: 0.0,
     alpha_hd: 1.0, centroid: [0.0, 0.2202], angle_deg: 0.0, size: 0.6181}   # the recorded team's
noise:
  measurement_std: 0.002    # m
  actuation_std: 0.02       # m/s
record: {every: 0.02}
