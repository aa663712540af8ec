# Every team law on the paper's Fig. 2 rod (`deformbench compare`), under the standard phase
# only: four grippers hold an elastic rod that starts as a shallow U (chord 0.90 m of a 1 m
# rod) and take a square shape at the size of their start. The deformation law runs eq. 11
# (H and the centroid constant, Prop. 2); the baselines hold the scale s = s_h(0), so every law
# aims at the same size. The start is the object's, the same for every seed: seeds perturb
# only the sensing and actuation noise. The grasp forces, the strain and the bending energy
# measure how hard each law loads the rod.
description: "compare: four grippers take a square on the Fig. 2 rod, standard phase (physics)"
simulator: mujoco
seed: 0
duration: 10.0
dt: 0.002                # physics step
control_dt: 0.01         # controller period (100 Hz)
team:
  shape: {points: [[0, 0], [0, 1], [1, 1], [1, 0]]}   # a square, in order along the rod
  max_speed: 0.2         # m/s, every law: a step from rest to full speed is an impact
controller: {law: deformation, gain: 1.5}
phases:
  - {strategy: standard}
noise:
  measurement_std: 0.001  # m
  actuation_std: 0.002    # m/s
object:
  kind: rod
  length: 1.0
  vertices: 40           # grasps default to vertices 0, 13, 26, 39
  radius: 0.005
  young: 1.0e6
  damping: 0.01
  mass: 0.1
  start: {arc_deg: 90}
grippers: {actuation: mocap, orientation_gain: 2.0}
record: {every: 0.02}
render: {enabled: false}
