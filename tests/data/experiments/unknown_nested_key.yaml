# `ki` is not a gain of the PD feedback.
name: unknown_nested_key
scene: ../../../models/tri_arm.xml
duration: 1.0
control:
  model: native
  feedback:
    position:
      kp: 400.0
      kd: 40.0
      ki: 1.0
    orientation: {kp: 400.0, kd: 40.0}
