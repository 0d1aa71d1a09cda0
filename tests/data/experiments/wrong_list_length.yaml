# The tri_arm arms have 6 joints; a1's torque_limit lists 5.
name: wrong_list_length
scene: ../../../models/tri_arm.xml
duration: 1.0
arms:
  a1:
    power_cap: 500.0
    torque_limit: [150, 150, 150, 28, 28]
