model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
scheme:
  wln: {tol: .nan}
