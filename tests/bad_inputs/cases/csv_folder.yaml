model: ../../../models/scene.xml
curve:
  type: polyline
  file: .
