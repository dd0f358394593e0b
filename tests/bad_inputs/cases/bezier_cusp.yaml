model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [40, 0, 0], [0, 0, 0]]
