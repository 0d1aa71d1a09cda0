# tri_arm.xml has arms a0, a1, a2 only.
name: unknown_arm
scene: ../../../models/tri_arm.xml
duration: 1.0
arms:
  all:
    power_cap: 2000.0
  a7:
    power_cap: 300.0
