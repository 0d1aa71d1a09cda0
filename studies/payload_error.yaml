# A wrong payload model: the controller believes a mass up to 30 % off the scene's 2 kg and a
# centre of mass up to 4.5 cm off (30 % of the box's 0.15 m half-width, the grasp radius),
# each point drawing its belief from its seed (`object.perturb`; what MuJoCo simulates stays
# the scene's box). Every belief runs with the tri_arm_circle feedback (PD, kp 400 1/s^2,
# kd 40 1/s) and without any (`control.feedback: none`, pure feed-forward): the report's
# model-error figure shows tracking and wrench agreement against the drawn error.
#
# 2 feedback settings x 16 seeds = 32 points; no baseline (the method is `dual` throughout).
description: believed payload mass and centre of mass off by up to 30 %, with and without feedback
base: ../experiments/tri_arm_circle.yaml
set:
  duration: 6.0
  object.perturb: {mass: 0.3, com: 0.045}
grid:
  control.feedback:
    - {position: {kp: 400.0, kd: 40.0}, orientation: {kp: 400.0, kd: 40.0}}
    - none
seed: {from: 1, count: 16}
baseline: none
series: true
record: false
