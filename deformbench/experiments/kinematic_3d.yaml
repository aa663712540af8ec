# The paper's strategies in 3D (docs/spatial.md): six robots whose desired shape is a regular
# octahedron start scattered in a 2 m cube. The standard law (eq. 11) takes the shape while H and
# the centroid stay constant; S1 then sets the team size to 1 m with the rotation R_h held
# exactly (the special robot's term adds R_h times a symmetric matrix to Sigma); S2 finally tilts
# the team by 60 degrees about the x axis without rescaling it (every robot turns the fitted
# shape, omega = -k_r log(R_1 R_h^T)). gamma, s_d and the rotation angle of R_h show the same
# character as the planar kinematic_rotate experiment.
description: "3D: octahedron team, standard law, S1 to 1 m, then S2 tilts it 60 deg about x"
seed: 3
duration: 24.0
simulator: kinematic
dt: 0.01
team:
  shape:
    points: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
  initial: {random: {spread: 2.0, center: [0, 0, 1.5]}}
controller: {law: deformation, gain: 2.0}
phases:
  - {until: 4.0, strategy: standard}                                # H and the centroid constant
  - {until: 14.0, strategy: fix_size, size: 1.0}                    # S1: s_d -> 1 m, R_h constant
  - {strategy: rotate, angle_deg: 60, axis: [1, 0, 0], k_r: -1.0}  # S2: R_h -> 60 deg about x
record: {every: 0.05}
