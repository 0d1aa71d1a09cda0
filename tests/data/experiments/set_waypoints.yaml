# Two small waypoints on the tri_arm box, for `coload run --set` on list items.
name: set_waypoints
scene: ../../../models/tri_arm.xml
duration: 0.05
trajectory:
  type: waypoints
  waypoints:
    - time: 0.02
      position: [0, 0, 0.001]
    - time: 0.04
      position: [0, 0, 0.002]
record:
  mcap: false
