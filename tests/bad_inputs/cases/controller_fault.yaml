model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
sim:
  duration: 0.6
  move_time: 0.3
  faults: [{time: 0.4, kind: controller, module: 3}]
