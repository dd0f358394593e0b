model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[1, 1, 1], [1, 1, 1], [1, 1, 1]]
