model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [abc, 6, 0], [12, 0, 0]]
