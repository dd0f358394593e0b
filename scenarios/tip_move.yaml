# End-effector move (paper section 2.4): the paper's 2-D shape is reached, then the tip visits
# three targets in turn. Only the last module re-solves (WLN from its current angles); the
# first two modules hold their joints.
name: tip_move
description: Paper section 2.4 - the tip moves through three targets with only the last module re-solving.
model: ../models/scene.xml
curve:
  type: bezier
  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]
  spacing: 0.02
base:
  align: tangent
scheme:
  method: modular                 # the tip moves to targets by the last module alone (paper section 2.4)
  module_joints: 8
  epsilon: 0.05
  k: 2
  grid: {min_deg: -70, max_deg: 70, step_deg: 5}
  threads: 0
sim:
  duration: 13.0
  move_time: 2.0
  tip_targets:                        # world positions; approach: the last link's x axis
    - {time: 4.0, pos: [14, -21, 0]}
    - {time: 7.0, pos: [10, -22, 3]}
    - {time: 10.0, pos: [5, -22, -2], approach: [0, -1, 0]}
render:
  width: 640
  height: 480
  fps: 10
  lookat: [8, -15, 0]
  distance: 36
  azimuth: 60
  elevation: -40
