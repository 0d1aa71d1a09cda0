# feedback is `none` or the PD gains, nothing else.
name: bad_feedback
scene: ../../../models/tri_arm.xml
duration: 1.0
control:
  feedback: off
