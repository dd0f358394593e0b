# A long serpenoid: 96 yaw/pitch joints in 12 modules (generated: hyperfit gen --name snake96
# --joints 96 --module 8 --out models/snake96.xml --scene models/scene96.xml). Each control
# tick solves its modules in two runs of six, side by side; the curvature wave of serpenoid.yaml
# travels along a body four times as long.
name: serpenoid96
description: Serpenoid curve on a 96-joint snake - 12 modules, two runs a tick, 0.125 Hz.
model: ../models/scene96.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [150, 0, 0]]
  spacing: 0.02
  motion:
    type: serpenoid
    amplitude: 0.25               # curvature (1 / model unit): the wave of serpenoid.yaml
    wavelength: 18                # model units: eight wavelengths along the 144-unit body
    frequency_hz: 0.125           # one period every 8 s (sim.duration)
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
  lookat: [72, 0, 0]
  distance: 150
  azimuth: 90
  elevation: -89.9
