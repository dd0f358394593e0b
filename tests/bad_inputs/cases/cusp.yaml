model: ../../../models/scene.xml
curve:
  type: polyline
  points: [[0, 0, 0], [20, 0, 0], [0, 0.1, 0]]
