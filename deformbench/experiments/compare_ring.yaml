# Every team law on a closed object (`deformbench compare`): five grippers hold an elastic
# ring at evenly spaced points (a regular pentagon of size 0.25 m at the start) and take a
# house-shaped pentagon, which is not an affine image of the start, while shrinking to
# s_d = 0.17 m (the deformation law runs S1, eq. 20; the baselines hold the scale s = s_1, so
# every law aims at the same size). Shrinking keeps every side (at most 0.23 m) below the
# 0.31 m of ring between grasps: at the start size, the grasps are already within 6 % of the
# ring's length between them, and any reshaping there would stretch the ring. The start is the
# object's, the same for every seed: seeds perturb only the sensing and actuation noise.
description: "compare: five grippers shrink an elastic ring into a house-shaped pentagon (physics)"
simulator: mujoco
seed: 0
duration: 10.0
dt: 0.002
control_dt: 0.01
team:
  shape:                 # counter-clockwise from robot 0, which holds vertex 0 (angle 0)
    points: [[1.0, 0.4], [0.0, 1.2], [-1.0, 0.4], [-0.8, -1.0], [0.8, -1.0]]
  max_speed: 0.2         # m/s, every law
controller: {law: deformation, gain: 1.5}
phases:
  - {strategy: fix_size, size: 0.17}
noise:
  measurement_std: 0.001  # m
  actuation_std: 0.002    # m/s
object:
  kind: ring
  length: 1.5669         # circumference of the 40-gon whose circumradius is 0.25 m
  vertices: 40           # grasps default to vertices 0, 8, 16, 24, 32
  radius: 0.005
  young: 1.0e6
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: false}
