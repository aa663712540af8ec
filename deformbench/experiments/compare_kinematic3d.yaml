# compare_kinematic in 3D (`deformbench compare`): six robots whose desired shape is a regular
# octahedron start at random in a 2 m cube and take the shape, with mild noise. Standard phase:
# the deformation law runs eq. 11 with Umeyama's H (H and the centroid constant); the baselines
# hold the scale s = s_h(0) of the start and fit their rotations in 3D (coordinate_free: the best
# proper rotation of the edges; anchored: the start's optimal similarity); affine's stress matrix
# has the kernel span{c_x, c_y, c_z, 1} (N >= 5 off a plane).
description: "compare in 3D: six robots from random starts take an octahedron at their start size, mild noise"
seed: 0
duration: 10.0
simulator: kinematic
dt: 0.01
team:
  shape:
    points: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
  initial: {random: {spread: 2.0}}
controller: {law: deformation, gain: 1.0}
phases:
  - {strategy: standard}
noise:
  measurement_std: 0.002    # m
  actuation_std: 0.005      # m/s
record: {every: 0.05}
