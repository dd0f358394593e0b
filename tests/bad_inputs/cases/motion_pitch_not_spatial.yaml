model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 0, 0], [15, 6, 0], [17, 12, 4], [23, 17, 8], [31, 15, 9]]
  motion: {type: serpenoid, amplitude: 0.3, wavelength: 12, frequency_hz: 0.5, pitch_amplitude: 0.1}
