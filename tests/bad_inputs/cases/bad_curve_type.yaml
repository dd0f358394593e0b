model: ../../../models/scene.xml
curve:
  type: spline
