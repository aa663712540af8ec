# Three grippers hold a cable (an open elastic rod in 3D, under gravity) at its ends and its
# middle. It starts as an arch in the vertical x-z plane, 0.4 m above the table (its tangent
# turns by 120 degrees from end to end). The desired shape is an isosceles triangle in that
# plane whose apex is as high above the chord as half the chord is long (the three points of
# a semicircle): S1 brings the ends together and lifts the middle, and the cable between them
# bends into a tall pointed arc (its ends keep their start tangents, 60 degrees up: the
# grippers keep their orientation relative to the team's fitted rotation). Then a 3D spin
# turns the arc rigidly by 90 degrees about the vertical axis, and the team stops.
description: "three grippers shape a cable into an arc in a vertical plane, then turn it 90 deg (3D physics)"
simulator: mujoco
duration: 18.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[-1, 0, 0], [0, 0, 1], [1, 0, 0]]}   # end, middle, end: in the x-z plane
  max_speed: 0.2
controller: {law: deformation, gain: 1.5}
phases:
  - {until: 6.0, strategy: fix_size, size: 0.30}      # the start size is 0.35 m
  - {until: 16.0, strategy: spin, rate_deg_s: 9.0, axis: [0, 0, 1]}
  - {until: 18.0, strategy: standard}
object:
  kind: cable
  length: 1.0
  vertices: 41           # grasps default to vertices 0, 20 and 40
  radius: 0.005
  young: 2.0e7            # E I = 9.8e-3 N m^2: stiff enough to stand as an arch
  mass: 0.05
  height: 0.4            # the chord's height above the table, m
  start: {arc_deg: -120} # negative: an arch bulging up (+z)
  stretch: inextensible
grippers: {actuation: mocap, orientation_gain: 5.0}
record: {every: 0.02}
render: {enabled: true, fps: 20, view: 0.55}
