# Herguedas et al., ICRA 2022, Sec. V-A and Fig. 2: four double integrators carry a sheet from a
# square at the origin to a rectangle at (10, 10), between two static circles, under the paper's
# gains (the phase's defaults: k_h = k_g = (4, 2), alpha_h = 1, alpha_g = 10, k_s = k_theta = (3, 1),
# k_0 = (0.2, 1)), alpha_i = 5 m/s^2, D_min = 1.35 m, D_max = 5 m, dt = 0.01 s, and the
# braking-distance barriers of docs/safety.md (eps = 3 h, eps' = h': barrier_gain 3, stretch_gain 1).
# Left open by the paper, chosen here: the square (side 2.12 m, turned 45 degrees) and the 3 x 2 m
# rectangle (theta_d = 0; size 1.80 m is its own, s_d = 1), the circles (radius 0.5 m; the lower
# one on robot 3's path, the upper one beside robot 1's), robots of radius 0.175 m (the paper's
# d_r = 0.35 m diameter) kept 0.25 m off the obstacles' surfaces (clearance), and bounds around the
# scene. Without the filter robot 3 runs through the lower circle (robot_obstacle counts it); with
# it no violation is counted and the target is still reached (gamma ~ 0 at 30 s).
# The paper's 16 virtual agents, 4 on each edge of the team polygon (safety.virtual_agents, eq. 30),
# keep the circles out of the formation (its Fig. 2, left: without them "it penetrates into the
# formation"). Points 1 cm apart on the edges, at every 0.05 s sample of the 30 s: with them none is
# inside a circle (the nearest 0.27 m off a surface); with the barriers on the robots alone
# (safety.virtual_agents=0) 144 samples have an edge point inside one (3.4 to 10.55 s, 0.49 m deep);
# without the filter, 15.
#     deformbench compare herguedas_square
description: "Herguedas et al. 2022 Fig. 2: four double integrators, square to rectangle at (10, 10) between two circles"
seed: 0
duration: 30.0            # s (the paper: the target is reached at about 25 s)
simulator: kinematic
dt: 0.01                  # s: the paper's control step
team:
  shape: {points: [[1.5, 1.0], [-1.5, 1.0], [-1.5, -1.0], [1.5, -1.0]]}
  initial: {points: [[1.5, 0.0], [0.0, 1.5], [-1.5, 0.0], [0.0, -1.5]]}
  dynamics: {model: double_integrator, max_accel: 5.0}
  radius: 0.175           # m
controller: {law: herguedas}
phases:
  - {strategy: herguedas, centroid: [10.0, 10.0], size: 1.8027756377319946, angle_deg: 0.0}
safety: {min_distance: 1.35, max_distance: 5.0, clearance: 0.25, virtual_agents: 4}
world:
  obstacles:
    - {shape: circle, center: [5.8, 3.3], radius: 0.5}    # on robot 3's path: hit without the filter
    - {shape: circle, center: [2.6, 6.6], radius: 0.5}    # beside robot 1's path
  bounds: {min: [-4.0, -4.0], max: [14.0, 14.0]}
record: {every: 0.05}     # s
compare:
  arms:
    barriers: {}          # the file as it is
    unfiltered: {safety: null}
    formation: {controller.law: displacement, phases: [{strategy: fix_size, size: 1.8027756377319946}],
                team.dynamics.velocity_gain: 10.0}   # a formation baseline (velocity filter, tracked)
