# Four robots carry a Meshless Shape Matching sheet (the journal successor's Sec. VI-B object,
# docs/msm.md): a 10 x 10 particle sheet of side 0.4 m, each robot holding a corner particle.
# The team first stretches the sheet to a wider square, then carries it to the right while it
# turns; the free particles follow shape matching (linear mode, stiffness alpha, blend beta).
description: "four robots carry a 10 x 10 MSM sheet: stretch it, then carry it while turning"
duration: 4.0
simulator: kinematic
dt: 0.001
team:
  shape: {points: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]}
  initial: {points: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]}
  max_speed: 0.3
controller: {law: deformation, gain: 2.0}
object: {model: msm, kind: sheet, length: 0.4, vertices: 10, alpha: 0.05, beta: 0.5, mode: linear, drag: 5.0}
phases:
  - {until: 1.5, strategy: fix_size, size: 0.7}
  - {strategy: spin, rate_deg_s: 20.0, centroid_velocity: [0.1, 0.0]}
record: {every: 0.01}
render: {enabled: false, fps: 25}
