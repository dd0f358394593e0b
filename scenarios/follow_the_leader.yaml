# Follow the leader: the base slides 12 units along its x axis (the insertion slide joint) while
# the body keeps to one fixed 3-D path; the head traces the path, the rest of the body follows.
# The path: a straight lead-in of `travel` along the base x axis, then the Bezier curve below
# (bends in yaw and pitch, curvature at most 0.08 per unit, length 37.7).
name: follow_the_leader
description: Follow the leader - the base inserts 12 units at 1.5 units/s along a fixed 3-D path.
model: ../models/scene_insertion.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [10, 0, 0], [16, 4, 1], [20, 10, 4], [25, 15, 7], [32, 15, 9]]
  spacing: 0.02
  motion:
    type: follow_the_leader
    speed: 1.5                    # model units per second: the whole travel takes 8 s
    travel: 12                    # lead-in length: the base starts at [-12, 0, 0]
    profile: constant             # constant | minimum_jerk (at rest at both ends)
base:
  align: tangent                  # no roll_deg: the slide cannot roll the base, so hyperfit picks
                                  # the roll the whole path suits (summary.json: base_roll_deg)
scheme:
  module_joints: 8
  epsilon: 0.05
  k: 2
  grid: {min_deg: -70, max_deg: 70, step_deg: 5}
  threads: 0
control:
  rate_hz: 250
sim:
  duration: 8.0
  move_time: 2.0
render:
  width: 640
  height: 480
  fps: 10
  lookat: [9, 7, 4]
  distance: 52
  azimuth: 60
  elevation: -35
