model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [40, 0, 0]]
  motion: {type: serpenoid, amplitude: 0.25, wavelength: 18, frequency_hz: 0.125}
control: {rate_hz: 250, joint_speed_limit: -1}
sim: {duration: 8, move_time: 2}
