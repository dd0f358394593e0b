# The paper's 2-D shape (Eq. 10) with gravity (-9.81 z, the curve is horizontal) and with
# gravity compensation (MuJoCo 2.2.2 has no gravcomp: the bias forces are fed forward from
# the controller). Compare with gravity_uncompensated.
name: gravity_compensated
description: Gravity on with feed-forward compensation (qfrc_bias into qfrc_applied) - the servos track as without gravity.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
  spacing: 0.02
base:
  align: tangent        # root body at the curve start, x along the initial tangent
scheme:
  module_joints: 8
  epsilon: 0.05
  k: 2
  grid: {min_deg: -70, max_deg: 70, step_deg: 5}
  threads: 0
sim:
  duration: 6.0
  move_time: 2.0
  gravity: true
  gravity_compensation: true
render:
  width: 640
  height: 480
  fps: 10
  lookat: [8, -12, 0]
  distance: 34
  azimuth: 0
  elevation: -20
