model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[5, 5, 5], [5, 5, 5], [5, 5, 5]]
