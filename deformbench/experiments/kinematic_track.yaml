# Prop. 6: the special robot 0 enforces a similarity H_1 = s_1 R(angle) (eq. 28) while the
# others run the standard law; H then tracks H_1 with dH/dt = -k_f1 (H - H_1), k_f1 = gain
# |c_0o|^2 / c_s = 1/3 /s here. Two targets: grow and turn, then shrink and turn back.
description: "Prop. 6: robot 0 steers a hexagon's size and angle through two targets"
seed: 2
duration: 30.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 6, radius: 1.0}}
  initial: {random: {spread: 1.5, center: [1.0, 0.5]}}
controller: {law: deformation, gain: 2.0}
phases:
  - {until: 15.0, strategy: track, size: 0.8, angle_deg: 45}
  - {strategy: track, size: 0.4, angle_deg: -30}
record: {every: 0.05}
