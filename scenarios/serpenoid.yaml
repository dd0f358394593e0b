# Serpenoid curve (Hirose): the curvature wave kappa(s, t) = amplitude sin(2 pi (f t - s / wavelength))
# travels along the body in the base's x-y plane; the base stays put. The scenario's curve only
# places the base (a straight line along world x: the base at the origin, x along world x).
name: serpenoid
description: Serpenoid curve - a planar curvature wave travels along the body, 0.125 Hz.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [40, 0, 0]]
  spacing: 0.02
  motion:
    type: serpenoid
    amplitude: 0.25               # curvature (1 / model unit): a yaw joint (every 3 units) bends about 43 deg at most
    wavelength: 18                # model units: two wavelengths along the 36-unit body
    frequency_hz: 0.125           # one period every 8 s (sim.duration): the 4 Hz servos lag a faster wave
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
  azimuth: 90
  elevation: -89.9
