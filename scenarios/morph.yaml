# Morph: the paper's 2-D curve rises into a 3-D one over 4 s (both resampled by normalized arc
# length, blended point by point with minimum-jerk weight). Both curves start at the origin with
# the same tangent, so the fixed base suits both.
name: morph
description: Morph - the paper's 2-D curve blends into a rising 3-D curve over 4 s.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
  spacing: 0.02
  motion:
    type: morph
    duration: 4                   # seconds, minimum-jerk timing
    to:                           # the same keys as curve (bezier | polyline | helix)
      type: bezier
      control_points: [[0, 0, 0], [8, 6, 0], [14, 2, 2], [14, -6, 4], [6, -12, 4], [4, -18, 2], [12, -24, 0]]
base:
  align: tangent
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
  lookat: [8, -12, 2]
  distance: 42
  azimuth: 60
  elevation: -35
