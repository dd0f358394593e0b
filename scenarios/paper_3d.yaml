# The paper's 3-D curve (Eq. 11): 24 joints, 3 modules of 8, links 1.5, eps 0.05, +-70 deg, 5 deg, k = 2.
name: paper_3d
description: Paper section 3.4, Figure 5 - a spatial degree-6 Bezier curve.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [12, -6, 0], [16, -12, 0], [8, -18, 2], [8, -24, 2], [12, -18, 4], [22, -12, 6]]
  spacing: 0.02
base:
  align: tangent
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
  lookat: [11, -12, 2]
  distance: 42
  azimuth: 60
  elevation: -35
