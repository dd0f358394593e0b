model: ../../../models/scene.xml
curve:
  type: polyline
  points: [[1, 2, 3], [1, 2, 3]]
