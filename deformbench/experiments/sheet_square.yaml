# Four grippers hold an elastic sheet (a membrane that stretches in its plane) at its corners.
# S1 stretches it by 0.1 % of its size, a spin turns it rigidly by 45 degrees (all robots turn
# together: S2, where only robot 0 drives the turn, would shear the slack-free sheet), then
# the team carries it 0.3 m along x and stops. orientation_gain 20 keeps the corner grippers
# turning with the sheet (a slower gripper lags by rate / k_a and shears the corners).
description: "four grippers at a sheet's corners: stretch, spin 45 deg, carry (physics)"
simulator: mujoco
duration: 28.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[-1, -1], [1, -1], [1, 1], [-1, 1]]}   # the corners, counter-clockwise
  max_speed: 0.2
controller: {gain: 1.5}
phases:
  - {until: 5.0, strategy: fix_size, size: 0.28313}       # the rest size is 0.28284 m
  - {until: 15.0, strategy: spin, rate_deg_s: 4.5}
  - {until: 25.0, strategy: standard, centroid_velocity: [0.03, 0.0]}
  - {until: 28.0, strategy: standard}
object:
  kind: sheet
  length: 0.4            # side, m
  vertices: 9            # per side; grasps default to the four corners
  radius: 0.005
  young: 1.0e5
grippers: {actuation: mocap, orientation_gain: 20.0}
record: {every: 0.02}
render: {enabled: true, fps: 25, view: 0.7}
