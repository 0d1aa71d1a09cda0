# The duration must be positive.
name: zero_duration
scene: ../../../models/tri_arm.xml
seed: 3
duration: 0
