# Spatial serpenoid: the yaw wave plus a pitch wave a quarter period ahead (sidewinding-like),
# integrated as a moving frame (yaw curvature about the frame's z, pitch about its y).
name: serpenoid_spatial
description: Spatial serpenoid - yaw and pitch curvature waves 90 deg apart, 0.125 Hz.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [40, 0, 0]]
  spacing: 0.02
  motion:
    type: serpenoid
    amplitude: 0.25               # yaw curvature (1 / model unit)
    wavelength: 18                # model units
    frequency_hz: 0.125           # one period every 8 s
    spatial: true
    pitch_amplitude: 0.12         # pitch curvature (1 / model unit)
    pitch_phase_deg: 90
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
  lookat: [18, 0, 0]
  distance: 45
  azimuth: 60
  elevation: -35
