# `minimum_power` is not a method name.
name: invalid_method
scene: ../../../models/tri_arm.xml
duration: 1.0
distributor:
  method: minimum_power
