# Strategy S2 (Sec. V-B): four robots with a square desired shape first set their size with S1
# (alpha_h constant), then rotate the team to alpha_1 = 90 degrees without rescaling it (eq. 24
# with z_0 = k_r (alpha_1 - alpha_h)): s_h stays constant and alpha_h converges at the rate
# -gain k_r |c_0o|^2 / c_s = 0.5 /s.
description: "S1 to 0.5 m, then S2 rotates a square team to 90 degrees at constant size"
seed: 1
duration: 20.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 4, radius: 1.0, angle_deg: 45}}   # a square with axis-aligned sides
  initial:                                                  # a skewed quadrilateral, alpha_h = -11 deg
    points: [[1.2, 0.6], [-0.6, 1.3], [-0.4, -0.3], [1.1, -1.0]]
controller: {law: deformation, gain: 2.0}
phases:
  - {until: 8.0, strategy: fix_size, size: 0.5}             # S1: s_d -> 0.5 m, alpha_h constant
  - {strategy: rotate, angle_deg: 90, k_r: -1.0}            # S2 until the end, s_h constant
record: {every: 0.05}
