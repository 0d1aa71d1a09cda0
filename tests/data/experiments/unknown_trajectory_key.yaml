# `speed` is not a key of a circle trajectory.
name: unknown_trajectory_key
scene: ../../../models/tri_arm.xml
duration: 1.0
trajectory:
  type: circle
  radius: 0.05
  period: 4.0
  speed: 2.0
