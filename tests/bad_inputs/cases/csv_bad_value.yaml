model: ../../../models/scene.xml
curve:
  type: polyline
  file: bad_points.csv
