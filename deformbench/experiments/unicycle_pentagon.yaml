# The paper's Fig. 3 pentagon (paper_fig3_pentagon.yaml: S1 to size 1 m under noise and a velocity
# bias) on a team of unicycles (docs/dynamics.md): each robot steers the point 5 cm ahead of its
# axle at the law's velocity by the Robotarium's near-identity diffeomorphism, turning at most
# 3 rad/s; q is that offset point. The robots start facing +x (heading0_deg: 0).
# Expect gamma to fall from 1.9 to the noise floor as in Fig. 3, a little later: a robot whose
# command points sideways must turn first, and at_limit marks the samples where a turn rate
# was clipped (the first second, then now and then when the actuation noise asks for a quick turn).
description: "Fig. 3 pentagon on unicycles: offset point 0.05 m, turn rate at most 3 rad/s"
seed: 0
duration: 30.0            # s
simulator: kinematic
dt: 0.01                  # s; the controller runs every step (control_dt = dt)
team:
  shape: {polygon: {sides: 5, radius: 1.0}}   # c_i: vertex 0 on top, counter-clockwise
  initial:                                    # the offset points' start, as Fig. 3's robots'
    points: [[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0], [0.8, 1.6]]
  dynamics:
    model: unicycle
    offset: 0.05          # m, l of v = cos th ux + sin th uy, w = (-sin th ux + cos th uy) / l
    max_turn_rate: 3.0    # rad/s
    heading0_deg: 0.0     # every robot faces +x at the start
controller:
  law: deformation
  gain: 1.0               # k_c
phases:
  - {strategy: fix_size, size: 1.0}           # S1 for the whole run: s_d -> 1 m
noise:
  measurement_std: 0.02   # m, on every measured coordinate
  actuation_std: 0.05     # m/s, on every commanded velocity coordinate
  bias: {robot: 2, velocity: [0.05, 0.0]}     # m/s, added to robot 2's velocity
record: {every: 0.05}     # s
