# Four arms move a 4 kg plate through three poses (lift, shift and turn, return).
name: quad_arm_waypoints
description: Four UR5e-class arms move a 4 kg plate through lift / shift-and-turn / return waypoints.
scene: ../models/quad_arm.xml
duration: 6.0
seed: 1
trajectory:
  type: waypoints
  waypoints:
    - {time: 1.5, position: [0.0, 0.0, 0.08]}
    - {time: 3.0, position: [0.05, 0.03, 0.08], rotation_deg: [0.0, 0.0, 15.0]}
    - {time: 4.5, position: [0.0, 0.0, 0.0], rotation_deg: [5.0, 0.0, 0.0]}
    - {time: 5.5, position: [0.0, 0.0, 0.0]}
distributor:
  method: dual
