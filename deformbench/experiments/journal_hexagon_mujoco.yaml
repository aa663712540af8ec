# The journal's Sec. VI-A in physics (docs/journal.md): six grippers hold an elastic flex ring
# (MuJoCo, a 40-gon of circumradius 0.25 m) at unevenly spaced vertices, so the team starts as
# an irregular hexagon inscribed in the ring, and take a regular hexagon of size 0.09 m, small
# enough that no side (0.09 m) is longer than the 0.118 m of ring between the closest grasps:
# the ring is never asked to stretch, it folds. The start is the object's, the same for every
# seed: seeds perturb the noise. The arms are journal_hexagon's, at this size and centre.
description: "journal Sec. VI-A in physics: six grippers reshape a flex ring into a hexagon, U_f against [23], [26], alpha_G = 0"
simulator: mujoco
seed: 0
duration: 4.0
dt: 0.002
control_dt: 0.01
team:
  shape: {polygon: {sides: 6, radius: 1.0, angle_deg: 0.0}}   # vertex 0 at angle 0, as the ring's vertex 0
  max_speed: 0.2            # m/s, every gripper
controller: {law: decoupled, gain: 1.0}
phases:
  - {strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.0, 0.0], angle_deg: 0.0, size: 0.09}
noise:
  measurement_std: 0.001    # m
  actuation_std: 0.002      # m/s
object:
  kind: ring
  length: 1.5669            # circumference of the 40-gon whose circumradius is 0.25 m
  vertices: 40
  grasp: [0, 3, 14, 20, 23, 34]
  radius: 0.005
  young: 1.0e6
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: false}
compare:
  arms:
    U_f_alpha_g10: {}
    displacement: {controller.law: displacement, phases: [{strategy: fix_size, size: 0.09}]}
    distance: {controller.law: distance, phases: [{strategy: fix_size, size: 0.09}]}
    U_f_alpha_g0: {"phases[0].alpha_g": 0.0}
  snapshots: [0.0, 0.5, 1.0, 4.0]
