# A power cap is a bound on tau^T W tau ((N m)^2): never negative.
name: negative_power_cap
scene: ../../../models/tri_arm.xml
duration: 1.0
arms:
  all:
    power_cap: 2000.0
  a2:
    weight: 1.0
    power_cap: -5.0
