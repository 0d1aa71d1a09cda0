# Three planar 3R arms lift a 2 kg plate 5 cm and tilt it 5 deg, then put it back.
name: planar_3arm_lift
description: Three planar arms lift a 2 kg plate by 0.05 m with a 5 deg tilt and return it (minimum-jerk waypoints).
scene: ../models/planar_3arm.xml
duration: 4.0
seed: 1
trajectory:
  type: waypoints
  waypoints:
    - {time: 1.5, position: [0.0, 0.0, 0.05], rotation_deg: [0.0, 5.0, 0.0]}
    - {time: 3.0, position: [0.0, 0.0, 0.0], rotation_deg: [0.0, 0.0, 0.0]}
distributor:
  method: dual
control:
  model: native
