# Another joint configuration, no code change: a planar snake of 24 pitch joints (generated:
# hyperfit gen --name planar24 --joints 24 --module 8 --pattern planar) on a wave in the
# vertical x-z plane, the plane its joints bend in. 3 modules of 8, links 1.5.
name: planar_wave
description: A 24-joint planar (all pitch) snake from the generator on a vertical S-shaped Bezier wave.
model: ../models/scene_planar24.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [10, 0, 9], [16, 0, -2], [22, 0, -9], [32.3, 0, 1]]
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
  duration: 8.0
  move_time: 2.0
render:
  width: 640
  height: 480
  fps: 10
  lookat: [16, 0, 0]
  distance: 31
  azimuth: 90
  elevation: -10
