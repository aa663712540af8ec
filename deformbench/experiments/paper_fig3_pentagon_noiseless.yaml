# The noiseless twin of paper_fig3_pentagon.yaml: same robots, start and strategy S1 (s_d -> 1 m),
# no noise and no bias. Theory (Prop. 4, Sec. V-B): alpha_h stays constant, s_h tracks s_1 with
# rate k_f1 = 0.2 /s, gamma decays to zero and the Prop. 3 distance bounds hold throughout.
description: "Fig. 3 without noise: five robots, regular pentagon, S1 to size 1 m"
seed: 0
duration: 30.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 5, radius: 1.0}}
  initial:
    points: [[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0], [0.8, 1.6]]
controller: {law: deformation, gain: 1.0}
phases:
  - {strategy: fix_size, size: 1.0}
record: {every: 0.05}
