# The journal's Sec. VI-B in physics (docs/journal.md): four grippers hold an elastic flex sheet
# (MuJoCo membrane, side 0.4 m, 9 x 9 vertices) at its corners and carry it to two consecutive
# targets under journal_sheet's perturbations (noise on U, saturation, unequal gains). A
# membrane (in the plane: it cannot buckle) is valid only for small strains, so the task is the
# journal's transport: the desired shape is the sheet's own square of grasps turned by 30 degrees,
# at its own size 0.283 m; what deforms the sheet is the perturbations and the laws' transients. The arms are journal_sheet's: U_f (alpha_G = 10
# alpha_H) and [23] (fix_size, carried by centroid_velocity).
description: "journal Sec. VI-B in physics: four grippers carry a flex sheet to two targets under noise, saturation, unequal gains"
simulator: mujoco
seed: 0
duration: 4.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[-0.073205, -0.273205], [0.273205, -0.073205], [0.073205, 0.273205], [-0.273205, 0.073205]]}
  max_speed: 0.2            # m/s, every gripper
controller: {law: decoupled, gain: [1.0, 0.7, 1.3, 0.85]}
phases:
  - {until: 2.0, strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.15, 0.05], angle_deg: 0.0, size: 0.283}
  - {strategy: decoupled, alpha_h: 1.0, alpha_g: 10.0, alpha_0: 1.0, alpha_theta: 1.0, alpha_s: 1.0,
     centroid: [0.3, -0.05], angle_deg: 0.0, size: 0.283}
noise:
  measurement_std: 0.002    # m
  actuation_std: 0.02       # m/s
object:
  kind: sheet
  length: 0.4
  vertices: 9               # grasps default to the four corners
  radius: 0.005
  young: 1.0e5
grippers: {actuation: mocap, orientation_gain: 20.0}
record: {every: 0.02}
render: {enabled: false}
compare:
  arms:
    U_f: {}
    displacement: {controller.law: displacement, phases: [
      {until: 2.0, strategy: fix_size, size: 0.283, centroid_velocity: [0.075, 0.025]},
      {strategy: fix_size, size: 0.283, centroid_velocity: [0.075, -0.05]}]}
  snapshots: [0.0, 1.0, 2.0, 4.0]
