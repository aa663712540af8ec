# The journal's Sec. VI-B (Aranda et al., IEEE Systems Journal 2022, Fig. 5): four robots carry a
# Meshless Shape Matching sheet (10 x 10 particles, side 0.4 m, a corner particle each) to two
# consecutive targets under perturbations: noise on U (measurement and actuation), saturation
# and unequal gains. The desired shape is a 0.5 x 0.3 m rectangle turned by 30 degrees, so the
# team stretches and turns the square sheet on the way to the first target (centroid (0.3, 0.1),
# size 0.35 m, by t = 4 s) and then carries it to the second (centroid (0.6, -0.1), size 0.3 m).
# The journal saturates each robot at its own speed limit (team.max_speed, one per robot). It gives
# no values: these spread -25 % to +25 % about 0.2 m/s, the slowest on the robot of the lowest
# gain (1) and the fastest on that of the highest (2), so saturation adds to the gains' inequality.
# The journal's 10 trials, `deformbench compare journal_sheet --seeds 5 --with
# 'team.max_speed=[0.15,0.1125,0.1875,0.135],[0.3,0.225,0.375,0.27]' --paired U_f`
# (docs/journal.md): 5 noise seeds x 2 saturation levels (these limits x 0.75 and x 1.5).
# The displacement arm ([23]) cannot steer the centroid: it is carried by centroid_velocity,
# the constant velocity that moves the target centroid between the targets over each phase.
description: "journal Sec. VI-B: four robots carry an MSM sheet to two targets under noise, saturation, unequal gains"
seed: 0
duration: 8.0
simulator: kinematic
dt: 0.001
team:
  shape: {points: [[-0.141506, -0.254904], [0.291506, -0.004904], [0.141506, 0.254904], [-0.291506, 0.004904]]}
  initial: {points: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]}   # the sheet's corners
  max_speed: [0.2, 0.15, 0.25, 0.18]   # m/s, robot i's limit (--with team.max_speed=... varies them)
controller: {law: decoupled, gain: [1.0, 0.7, 1.3, 0.85]}    # the journal's non-identical gains
object: {model: msm, kind: sheet, length: 0.4, vertices: 10, alpha: 0.05, beta: 0.5, mode: linear, drag: 5.0}
phases:                     # U_f (eq. 18), alpha_G = 10 alpha_H as in Sec. VI-A
  - {until: 4.0, strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.3, 0.1], angle_deg: 0.0, size: 0.35}
  - {strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.6, -0.1], angle_deg: 0.0, size: 0.3}
noise:
  measurement_std: 0.002    # m
  actuation_std: 0.02       # m/s
record: {every: 0.02}
compare:
  arms:
    U_f: {}                 # the file as it is
    displacement: {controller.law: displacement, phases: [
      {until: 4.0, strategy: fix_size, size: 0.35, centroid_velocity: [0.075, 0.025]},
      {strategy: fix_size, size: 0.3, centroid_velocity: [0.075, -0.05]}]}
  snapshots: [0.0, 1.0, 4.0, 5.0, 8.0]
