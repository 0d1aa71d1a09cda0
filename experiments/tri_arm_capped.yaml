# The tri_arm circle with a tight power cap on a1: the cap binds on part of every lap and the
# capped optimum shifts load to a0 and a2. Compare with `--method unconstrained`.
name: tri_arm_capped
description: tri_arm_circle with a 315 (N m)^2 cap on a1, binding on part of each lap.
scene: ../models/tri_arm.xml
duration: 10.0
seed: 1
arms:
  all:
    power_cap: 2000.0
  a1:
    power_cap: 315.0
trajectory:
  type: circle
  radius: 0.05
  period: 4.0
  plane: xy
  ramp: 2.0
  orientation: {axis: [0, 0, 1], amplitude_deg: 5.0, period: 4.0}
distributor:
  method: dual
  on_infeasible: balanced
