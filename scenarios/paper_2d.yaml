# The paper's 2-D curve (Eq. 10): 24 joints, 3 modules of 8, links 1.5, eps 0.05, +-70 deg, 5 deg, k = 2.
name: paper_2d
description: Paper section 3.3, Figure 4 - a planar degree-6 Bezier curve.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
  spacing: 0.02
base:
  align: tangent        # root body at the curve start, x along the initial tangent
scheme:
  module_joints: 8
  epsilon: 0.05
  k: 2
  grid: {min_deg: -70, max_deg: 70, step_deg: 5}
  threads: 0
sim:
  duration: 6.0
  move_time: 2.0
render:
  width: 640
  height: 480
  fps: 10
  lookat: [8, -11, 0]
  distance: 40
  azimuth: 90
  elevation: -89.9
