model: nan_model.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [30, 0, 0]]
scheme:
  module_joints: 7
