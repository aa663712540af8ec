# The paper's first simulation (Sec. VI, Fig. 2) in physics: four grippers rigidly grasp an
# elastic rod that starts fairly stretched out (a shallow U, chord 0.90 m of a 1 m rod); the
# desired shape is a square; robot 0 (the leftmost, the paper's robot 1) is the special robot.
# Three phases: S1 to a size, S1 to a smaller size, S2 to a rotation; eq. 31 turns the grippers.
# Sizes keep s_h |c_i,i+1| (0.25 m, then 0.20 m) below the 0.33 m of rod between grasps, so
# the commands never ask the "inextensible" rod to stretch (docs/design.md section 1).
description: "Fig. 2: four grippers on an elastic rod, S1, S1 smaller, then S2 (physics)"
simulator: mujoco
seed: 0
duration: 30.0
dt: 0.002                # physics step
control_dt: 0.01         # controller period (100 Hz)
team:
  shape: {points: [[0, 0], [0, 1], [1, 1], [1, 0]]}   # a square, in order along the rod
  max_speed: 0.2         # softens the start (a step from rest to full speed is an impact)
controller: {law: deformation, gain: 1.5}
phases:
  - {until: 10.0, strategy: fix_size, size: 0.18}
  - {until: 20.0, strategy: fix_size, size: 0.14}
  - {until: 30.0, strategy: rotate, angle_deg: 60, k_r: -2.0}
object:
  kind: rod
  length: 1.0
  vertices: 40           # grasps default to vertices 0, 13, 26, 39
  radius: 0.005
  young: 1.0e6
  damping: 0.01
  mass: 0.1
  start: {arc_deg: 90}   # a U whose tangent turns by 90 degrees end to end
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: true, fps: 25, width: 640, height: 480, view: 0.55}
