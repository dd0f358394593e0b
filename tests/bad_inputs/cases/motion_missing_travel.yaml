model: ../../../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 0, 0], [15, 6, 0], [17, 12, 4], [23, 17, 8], [31, 15, 9]]
  motion: {type: follow_the_leader, speed: 1.5}
