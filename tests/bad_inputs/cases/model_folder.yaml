model: .
curve:
  type: bezier
  control_points: [[0, 0, 0], [30, 0, 0]]
