# A single gripper (issue 24): one clamping gripper holds a rod by its left end edge, the rod
# sticking out sideways under gravity in its plane (a vertical workspace seen from the side), a
# cantilever sagging under its own weight (docs/physics.md, "A single gripper"). It settles for
# 1 s, then the phases' centroid_velocity carries it 0.1 m to the right: the rod trails behind
# the gripper and swings back. One robot has no shape to steer (gamma = 0, H = I): it runs the
# standard law, u = 0, plus the transport velocity.
description: "one gripper holds a rod sticking out sideways under gravity, a cantilever, and carries it (physics)"
simulator: mujoco
duration: 2.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[0, 0]]}     # one point: one gripper
phases:
  - {until: 1.0, strategy: standard}                           # hold still: the rod sags
  - {until: 2.0, strategy: standard, centroid_velocity: [0.1, 0.0]}
object:
  kind: rod
  length: 0.5
  vertices: 21                  # the gripper clamps vertices 0 and 1 (the left end edge)
  radius: 0.01
  young: 2.0e7                  # E I = 0.157 N m^2: the tip sags by about 10 % of the length
  mass: 0.05
  damping: 0.1
gravity: [0, -9.81]
grippers: {actuation: mocap, orientation_gain: 0}   # eq. 31 needs neighbours: the grip keeps its turn
record: {every: 0.02}
render: {enabled: false}
