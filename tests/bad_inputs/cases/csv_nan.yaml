model: ../../../models/scene.xml
curve:
  type: polyline
  file: csv_nan.csv
