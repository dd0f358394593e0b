model: ../../../models/scene.xml
curve:
  type: polyline
  points: [[0, 0, 0], [2000000, 0, 0]]
