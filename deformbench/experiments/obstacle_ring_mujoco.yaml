# The actuated ring (actuated_ring.yaml: five 1 kg bases whose motors track the law's velocity
# commands) carried 0.9 m along +x between two columns of the world, which stand in the physics
# scene (docs/world.md, "In the MuJoCo testbed"), by the standard law with a centroid velocity
# of 0.15 m/s. The circle's edge reaches 0.04 m into the upper bases' path. The safety filter
# keeps the bases safety.clearance = 0.06 m off the columns; they track the filtered velocity
# with a lag (velocity_gain 20 /s within 2 m/s^2), so at times they slip inside the clearance
# (the filter's status "relaxed", reported) but never within team.radius (robot_obstacle 0).
# Without the filter (--set safety=null) a base drives into the circle and its body disc
# (team.radius, docs/world.md) holds it against the column (robot_obstacle > 0: the disc's
# contacts, 42 samples) and the team ends 7 cm behind the filtered one, whose ring is wholly
# past the columns. The ring's own contacts with the columns are counted (object_obstacle).
description: "five actuated bases carry a ring between two columns (physics, double integrators, a world)"
simulator: mujoco
duration: 6.0
dt: 0.002
control_dt: 0.01
team:
  shape: {polygon: {sides: 5, radius: 1.0, angle_deg: 0}}
  max_speed: 0.2
  radius: 0.03
  dynamics: {model: double_integrator, velocity_gain: 20.0, max_accel: 2.0, mass: 1.0, damping: 0.0,
             max_torque: 1.0}
controller: {gain: 1.5}
phases:
  - {until: 6.0, strategy: standard, centroid_velocity: [0.15, 0.0]}
object:
  kind: ring
  length: 1.5669         # circumference of the 40-gon whose circumradius is 0.25 m
  vertices: 40           # grasps default to vertices 0, 8, 16, 24, 32
  radius: 0.005
  young: 1.0e6
world:
  obstacles:
    - {shape: circle, center: [0.6, 0.3], radius: 0.08}
    - {shape: box, center: [0.6, -0.42], size: [0.16, 0.12]}
safety: {min_distance: 0.05, clearance: 0.06}
grippers: {orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: false}
