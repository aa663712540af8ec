# Herguedas et al., ICRA 2022, Sec. V-B and Figs. 3-4: five double integrators carry a sheet from a
# square to a pentagon at (10, 10) past three obstacles, two of them moving, with noise on U, under
# the gains of herguedas_square, D_min = 0.5 + 0.35 m between robots, dt = 0.03 s and the
# braking-distance barriers of docs/safety.md.
# Left open by the paper, chosen here: the square (side 3 m, robot 3 at the middle of its lower
# side), the pentagon (circumradius 1.5 m, theta_d = 0), the obstacles (a static circle on robot
# 3's path, a circle drifting down-right into robot 1 at about 5 s, a box on waypoints into robot 3
# at about 8 s, then away from the target), the clearance 0.3 m off their surfaces (the paper:
# 1 + d_r from their centres), and the noise: "+-5 % of alpha_i on U" as Gaussian noise of the
# same variance, std 0.05 alpha_i / sqrt(3) = 0.144 m/s^2 (noise.actuation_std). The noise acts
# after the filter, whose guarantee is for the command as sent: the static circle sits where the
# barriers deflect robot 3 past it rather than hold it pressed against it for seconds (there,
# noise pushed h to -1e-3 in a first layout; the paper: with noise "it might be necessary to
# increase the safety distance"). Without the filter robots run into all three obstacles
# (robot_obstacle counts them); with it none does, every barrier stays >= 0 and the target is
# reached. The paper's 15 virtual agents, 3 on each edge (safety.virtual_agents, eq. 30), keep the
# obstacles out of the formation: points 1 cm apart on the edges, at every 0.06 s sample of the
# 40 s, none inside an obstacle with them (the nearest 0.31 m off a surface); 61 samples with an
# edge point inside one with the barriers on the robots alone (safety.virtual_agents=0, 4.74 to
# 9.36 s, 0.39 m deep), 55 without the filter.
#     deformbench compare herguedas_pentagon
description: "Herguedas et al. 2022 Fig. 3: five double integrators, square to pentagon at (10, 10), two moving obstacles"
seed: 0
duration: 39.96           # s (the paper plots 40 s; a multiple of dt, and half of it too)
simulator: kinematic
dt: 0.03                  # s: the paper's control step
team:
  shape: {polygon: {sides: 5, radius: 1.5, angle_deg: 90.0}}
  initial: {points: [[1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5], [0.0, -1.5], [1.5, -1.5]]}
  dynamics: {model: double_integrator, max_accel: 5.0}
  radius: 0.175           # m
controller: {law: herguedas}
phases:
  - {strategy: herguedas, centroid: [10.0, 10.0], size: 1.5, angle_deg: 0.0}
noise: {actuation_std: 0.144}   # m/s^2 on U (m/s on the formation arm's velocity commands)
safety: {min_distance: 0.85, max_distance: 5.0, clearance: 0.3, virtual_agents: 3}
world:
  obstacles:
    - {shape: circle, center: [5.4, 2.5], radius: 0.4}                         # static, on robot 3's path
    - {shape: circle, center: [2.2, 8.9], radius: 0.4, velocity: [0.5, -0.5]}  # moving into robot 1 at about 5 s
    - {shape: box, size: [0.8, 0.6], angle_deg: 30,
       waypoints: [{t: 0.0, at: [15.0, 6.0]}, {t: 8.0, at: [9.3, 6.9]}, {t: 20.0, at: [16.0, 12.0]}]}
  bounds: {min: [-4.0, -4.0], max: [15.0, 15.0]}
record: {every: 0.06}     # s
compare:
  arms:
    barriers: {}          # the file as it is
    unfiltered: {safety: null}
    formation: {controller.law: displacement, phases: [{strategy: fix_size, size: 1.5}],
                team.dynamics.velocity_gain: 10.0}   # a formation baseline (velocity filter, tracked)
