# `all` gives a 2-number torque_limit to 6-joint arms; a0 overrides only its power_cap.
name: wrong_list_length_in_all
scene: ../../../models/tri_arm.xml
duration: 1.0
arms:
  all:
    torque_limit: [150, 150]
  a0:
    power_cap: 500.0
