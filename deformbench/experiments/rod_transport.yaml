# Carry the rod across the workspace while holding its shape: S1 sets the team size, then a
# common centroid velocity (eq. 17: it changes neither H nor gamma) carries the team 0.6 m along
# x, then up 0.4 m while the team spins by 45 degrees at constant size, then it stops.
description: "carry the rod across the workspace holding its shape, spinning on the way (physics)"
simulator: mujoco
duration: 28.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[0, 0], [0, 1], [1, 1], [1, 0]]}
  max_speed: 0.2
controller: {gain: 1.5}
phases:
  - {until: 8.0, strategy: fix_size, size: 0.16}
  - {until: 16.0, strategy: standard, centroid_velocity: [0.075, 0.0]}
  - {until: 24.0, strategy: spin, rate_deg_s: 5.625, centroid_velocity: [0.0, 0.05]}
  - {until: 28.0, strategy: standard}
object:
  kind: rod
  length: 1.0
  vertices: 40
  radius: 0.005
  young: 1.0e6
  start: {arc_deg: 90}
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: true, fps: 25, view: 0.9}
