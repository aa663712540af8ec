# The Fig. 3 pentagon (paper_fig3_pentagon: S1 to size 1 m under noise and a velocity bias) in a
# world (docs/world.md): two static circles and a box that drifts left across the top, inside
# bounds. The law does not know the obstacles: they are geometry for the violation counters.
# The circle at (-1.1, -0.25) lies on robot 1's path, so the unfiltered law drives robot 1
# through it (robot_obstacle counts the samples, from about 4.7 s to 8.9 s); the other circle
# sits inside the final pentagon and the box passes above the team, untouched.
description: "Fig. 3 pentagon among two circles and a moving box: robot 1 runs through a circle"
seed: 0
duration: 30.0            # s
simulator: kinematic
dt: 0.01                  # s
team:
  shape: {polygon: {sides: 5, radius: 1.0}}
  initial:
    points: [[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0], [0.8, 1.6]]
  radius: 0.05            # m: robots are discs of this radius for the counters
controller:
  law: deformation
  gain: 1.0
phases:
  - {strategy: fix_size, size: 1.0}
noise:
  measurement_std: 0.02   # m
  actuation_std: 0.05     # m/s
  bias: {robot: 2, velocity: [0.05, 0.0]}
record: {every: 0.05}     # s
world:
  obstacles:
    - {shape: circle, center: [-1.1, -0.25], radius: 0.12}    # on robot 1's path: hit
    - {shape: circle, center: [0.4, 0.0], radius: 0.2}        # inside the final pentagon
    - {shape: box, center: [2.2, 1.6], size: [0.3, 0.3], angle_deg: 20, velocity: [-0.1, 0.0]}
  bounds: {min: [-2.5, -2.0], max: [2.5, 2.0]}
