# Four grippers hold a cloth lying on the table at its corners (a 2D flex in 3D that stretches
# and bends, under gravity). S1 closes the team to 90 % of the cloth's size while it rises
# 0.3 m (centroid_velocity), so that the cloth comes off the table and hangs slack between the
# corners, held as a square; S2 tilts the square by 30 degrees about the x axis (the 3D S2
# turns the whole fitted shape: every robot moves by omega x H c_io); then the team carries it
# 0.4 m along x and stops. The grippers keep their start orientation relative to the team's
# fitted rotation R_h (grippers.orientation_gain), so they tilt with the cloth.
description: "four grippers lift a cloth from the table, hold it as a square, tilt it 30 deg, carry it (3D physics)"
simulator: mujoco
duration: 16.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]}   # the corners, counter-clockwise
  max_speed: 0.2
controller: {law: deformation, gain: 1.5}
phases:
  - {until: 3.0, strategy: fix_size, size: 0.32, centroid_velocity: [0.0, 0.0, 0.1]}   # the rest size is 0.354 m
  - {until: 5.0, strategy: fix_size, size: 0.32}
  - {until: 11.0, strategy: rotate, angle_deg: 30, axis: [1, 0, 0], k_r: -1.0}
  - {until: 15.0, strategy: standard, centroid_velocity: [0.1, 0.0, 0.0]}
  - {until: 16.0, strategy: standard}
object:
  kind: cloth
  length: 0.5            # side, m
  vertices: 11           # per side; grasps default to the four corners
  radius: 0.003          # half the thickness, m
  young: 1.0e5
  mass: 0.1
grippers: {actuation: mocap, orientation_gain: 5.0}
record: {every: 0.02}
render: {enabled: true, fps: 20, view: 0.45}
