# A longer robot: 48 yaw/pitch joints in 6 modules of 8 (generated: hyperfit gen --name snake48
# --joints 48 --module 8 --out models/snake48.xml --scene models/scene48.xml), links 1.5, on a
# helix of radius 8 and pitch 10 about the z axis, 1.41 turns (arc length 72.3).
name: snake48_helix
description: A 48-joint yaw/pitch snake in 6 modules on a helix of radius 8, pitch 10, 1.41 turns.
model: ../models/scene48.xml
curve:
  type: helix
  radius: 8
  pitch: 10
  turns: 1.411
  center: [0, 0, 0]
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
  lookat: [0, 0, 8]
  distance: 34
  azimuth: 45
  elevation: -20
