# The second waypoint's time is before the first's.
name: waypoint_times_not_increasing
scene: ../../../models/tri_arm.xml
duration: 3.0
trajectory:
  type: waypoints
  waypoints:
    - time: 1.5
      position: [0.0, 0.0, 0.05]
    - time: 1.0
      position: [0.0, 0.0, 0.0]
