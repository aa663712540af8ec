# Transport (the decoupling after eq. 17): a velocity common to every robot moves the centroid and
# changes neither H nor gamma. Four robots with a 2:1 rectangle as desired shape set their size
# (S1), carry the shape to the right, then carry it up while it spins at constant size.
description: "transport: S1, then move the centroid, then move while spinning; speed-limited"
seed: 3
duration: 24.0
simulator: kinematic
dt: 0.01
team:
  shape: {points: [[0, 0], [2, 0], [2, 1], [0, 1]]}   # m; only the shape matters, not its size
  initial: {random: {spread: 1.0}}
  max_speed: 0.6          # m/s per robot: commands above it are scaled down
controller: {law: deformation, gain: 2.0}
phases:
  - {until: 6.0, strategy: fix_size, size: 0.5}
  - {until: 14.0, strategy: standard, centroid_velocity: [0.25, 0.0]}
  - {strategy: spin, rate_deg_s: 9.0, centroid_velocity: [0.0, 0.2]}
record: {every: 0.05}
