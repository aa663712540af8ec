# The five-gripper ring of ring_pentagon, carried by actuated bases instead of mocap grippers:
# each base is a 1 kg body on slides x, y and a hinge whose motors track the law's velocity
# commands (team.dynamics, docs/dynamics.md "In MuJoCo"), within 2 m/s^2 per axis. MuJoCo
# integrates the bases between controller calls. S1 shrinks the pentagon, then S2 turns it.
description: "five actuated bases on an elastic ring: S1 shrink, S2 turn 30 deg (physics, double integrators)"
simulator: mujoco
duration: 4.0
dt: 0.002
control_dt: 0.01
team:
  shape: {polygon: {sides: 5, radius: 1.0, angle_deg: 0}}
  max_speed: 0.2
  dynamics: {model: double_integrator, velocity_gain: 20.0, max_accel: 2.0, mass: 1.0, damping: 0.0,
             max_torque: 1.0}
controller: {gain: 1.5}
phases:
  - {until: 2.0, strategy: fix_size, size: 0.17}
  - {until: 4.0, strategy: rotate, angle_deg: 30, k_r: -1.0}
object:
  kind: ring
  length: 1.5669         # circumference of the 40-gon whose circumradius is 0.25 m
  vertices: 40           # grasps default to vertices 0, 8, 16, 24, 32
  radius: 0.005
  young: 1.0e6
grippers: {orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: false}
