model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 0, 0], [15, 6, 0], [17, 12, 4], [23, 17, 8], [31, 15, 9]]
  motion:
    type: morph
    duration: 2
    to: {type: bezier, control_points: [[0, 0, 0], [12, .inf, 0], [30, 5, 0]]}
