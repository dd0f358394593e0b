model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
sim:
  duration: 1.0
  move_time: 0.5
  faults: [{time: 0.3, kind: nan_state, module: 2}]
