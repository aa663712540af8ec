# Five grippers hold a closed elastic loop (a hose, an elastic band) at evenly spaced points and
# keep a regular pentagon while the special robot 0 shrinks it (S1), turns it by 45 degrees (S2)
# and widens it again (S1). The grasps start on the circle, already a pentagon (gamma(0) ~ 0):
# the run shows S1 and S2 holding a closed object's shape while they resize and rotate it.
# The pentagon's side (0.20 m, then 0.23 m) stays below the 0.31 m of ring between grasps.
description: "five grippers on an elastic ring: S1 shrink, S2 turn 45 deg, S1 widen (physics)"
simulator: mujoco
duration: 32.0
dt: 0.002
control_dt: 0.01
team:
  shape: {polygon: {sides: 5, radius: 1.0, angle_deg: 0}}
  max_speed: 0.2
controller: {gain: 1.5}
phases:
  - {until: 10.0, strategy: fix_size, size: 0.17}
  - {until: 24.0, strategy: rotate, angle_deg: 45, k_r: -1.0}
  - {until: 32.0, strategy: fix_size, size: 0.20}
object:
  kind: ring
  length: 1.5669         # circumference of the 40-gon whose circumradius is 0.25 m
  vertices: 40           # grasps default to vertices 0, 8, 16, 24, 32
  radius: 0.005
  young: 1.0e6
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: true, fps: 25, view: 0.5}
