model: ../../../models/scene.xml
curve:
  type: polyline
  file: nothere.csv
