# The journal's Sec. VI-A (Aranda et al., IEEE Systems Journal 2022, Fig. 4): six robots take a
# regular hexagon from a large deformation, under four arms side by side (`deformbench compare
# journal_hexagon --seeds 1`): the decoupled full controller U_f (eq. 18) with alpha_G = 10
# alpha_H, the displacement-based law of its ref. [23], the distance-based law of [26], and U_f
# with alpha_G = 0. The hexagon is the journal's: radius 1 m about the origin (size 1 m), angle 0.
# The journal prints no start; this one (ours) is where its claim shows: the team polygon of U_f
# with the affine term never self-intersects, where [23]'s and alpha_G = 0's do (docs/journal.md).
# `deformbench run journal_hexagon` runs the file itself: U_f with alpha_G = 10 alpha_H.
description: "journal Sec. VI-A: six robots to a hexagon from a large deformation, U_f against [23], [26], alpha_G = 0"
seed: 0
duration: 10.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 6, radius: 1.0}}   # c_i: vertex 0 on top, counter-clockwise
  initial:
    points: [[1.466453, -0.472335], [0.612874, -0.063581], [-1.345261, -0.84018], [-1.473206, 0.711978],
             [-0.404306, 0.601136], [-0.027117, 0.550031]]
controller: {law: decoupled, gain: 1.0}
phases:
  - {strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.0, 0.0], angle_deg: 0.0, size: 1.0}
record: {every: 0.05}     # s; the self-intersection counts are of these samples
compare:
  arms:                   # the columns of Fig. 4, top to bottom
    U_f_alpha_g10: {}     # the file as it is
    displacement: {controller.law: displacement, phases: [{strategy: fix_size, size: 1.0}]}
    distance: {controller.law: distance, phases: [{strategy: fix_size, size: 1.0}]}
    U_f_alpha_g0: {"phases[0].alpha_g": 0.0}
  snapshots: [0.0, 0.15, 0.5, 10.0]
