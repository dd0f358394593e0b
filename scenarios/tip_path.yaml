# Tip path: the body keeps the paper's 2-D curve; the tip target follows a Bezier path from the
# curve's end over 4 s (minimum-jerk timing), the last module re-solving as in paper 2.4.
name: tip_path
description: Tip path - the tip target follows a 3-D Bezier path for 4 s while the body holds the paper's 2-D curve.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
  spacing: 0.02
  motion:
    type: tip_path
    duration: 4                   # seconds, minimum-jerk timing
    control_points: [[12, -24, 0], [15, -22, 0], [12, -21, 3], [10, -22, 3]]  # world; the first is the curve's end
base:
  align: tangent
scheme:
  method: modular                 # the tip moves to targets by the last module alone (paper section 2.4)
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
  lookat: [8, -15, 0]
  distance: 36
  azimuth: 60
  elevation: -40
