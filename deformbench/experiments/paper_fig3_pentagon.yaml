# The paper's second simulation (Sec. VI, Fig. 3): five robots whose desired shape is a regular
# pentagon follow strategy S1 to fix the team size at s_1 = s_d = 1 m, with Gaussian noise on
# every robot's measured position and commanded velocity, and a systematic velocity error on one
# robot. The paper gives no numbers for the start or the noise levels: these are ours.
# Expect gamma to fall from 1.9 to a small noise floor and s_d to settle at 1 m while the biased
# robot drags the whole team slowly to the right.
description: "Fig. 3: five robots, regular pentagon, S1 to size 1 m under noise and a velocity bias"
seed: 0
duration: 30.0            # s; the size converges with rate k_f1 = gain |c_0o|^2 / c_s = 0.2 /s
simulator: kinematic
dt: 0.01                  # s, Euler step; the controller runs every step (control_dt = dt)
team:
  shape: {polygon: {sides: 5, radius: 1.0}}   # c_i: vertex 0 on top, counter-clockwise
  initial:                                    # an irregular start; robot 0 is the special one
    points: [[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0], [0.8, 1.6]]
controller:
  law: deformation
  gain: 1.0               # k_c, common to all robots (Props. 2-6 need one gain)
phases:
  - {strategy: fix_size, size: 1.0}           # S1 for the whole run: s_d -> 1 m
noise:
  measurement_std: 0.02   # m, on every measured coordinate
  actuation_std: 0.05     # m/s, on every commanded velocity coordinate
  bias: {robot: 2, velocity: [0.05, 0.0]}     # m/s, added to robot 2's velocity
record: {every: 0.05}     # s
