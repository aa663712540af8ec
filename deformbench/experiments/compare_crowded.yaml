# A crowded scene for `deformbench compare` and the safety filter: eight robots start at random
# in a 1.5 m square, no two closer than 0.2 m, and take a regular octagon of size 0.8 m (0.61 m
# sides) with fix_size, so every law moves robots across each other's paths. Robots are discs
# of 0.1 m radius: two closer than 0.2 m collide. Without a filter every law brings some pair
# closer than that; with it none does (no noise here: the filter's guarantee is for exact
# sensing and actuation). Compare them with the safety filter on:
#     deformbench compare compare_crowded --seeds 10 --with 'safety=null,{min_distance: 0.2, max_speed: 1.0}'
description: "compare: eight robots from a crowded random start take an octagon (collisions without a filter)"
seed: 0
duration: 8.0
simulator: kinematic
dt: 0.01
team:
  shape: {polygon: {sides: 8, radius: 1.0}}
  initial: {random: {spread: 1.5, min_distance: 0.2}}
controller: {law: deformation, gain: 1.0}
phases:
  - {strategy: fix_size, size: 0.8}
record: {every: 0.05}
