# Every team law against the others on one scene (`deformbench compare`): five robots whose
# desired shape is a regular pentagon start at random in a 2 m square (the seed draws the start
# and the noise) and take the shape. Standard phase: the deformation law runs eq. 11 (H and the
# centroid constant, Prop. 2); the baselines hold the scale s = s_h(0) of the start, so every
# law aims at the same size (docs/design.md section 2). All share k = 1; the complete-graph laws
# (displacement, coordinate_free) then converge N = 5 times faster, so read rates with that in
# mind. Try `--set 'phases=[{strategy: fix_size, size: 0.8}]'` for a size change (S1).
description: "compare: five robots from random starts take a pentagon at their start size, mild noise"
seed: 0
duration: 10.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 5, radius: 1.0}}
  initial: {random: {spread: 2.0}}
controller: {law: deformation, gain: 1.0}
phases:
  - {strategy: standard}
noise:
  measurement_std: 0.002    # m
  actuation_std: 0.005      # m/s
record: {every: 0.05}
