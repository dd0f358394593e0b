model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [3, 1, 0], [6, 0, 0]]
