# The price of a power cap: the tri_arm circle (a 2 kg box round a 5 cm circle, yawing +-5 deg)
# with a1's cap from loose to infeasible, under every capped method that minimises power
# (paper, dual, socp: they must agree on every run's energy), each paired with the
# unconstrained run at the same cap (the baseline, added automatically).
#
# a1 alone can always be relieved entirely (a 6-joint arm reaches any torque, so its power can
# go to 0 while a0 and a2 carry the box), so the caps become infeasible only when a0's and
# a2's caps bind too: they are set to 1000 (N m)^2 here. a1's unconstrained peak is 324 (N m)^2:
# 2000 never binds, 315 binds on part of each lap, 150 and 60 bind harder (s* up to 0.64 and
# 0.82), 20 and 5 are infeasible on much of the lap (s* > 1: measured over the first 4 s, 20
# is infeasible on 2648 of 4000 steps; `on_infeasible: balanced` then applies the balanced
# distribution and counts the step).
#
# 6 caps x 3 methods = 18 points, + 6 unconstrained twins = 24 points.
description: energy cost of a1's power cap, loose to infeasible, paper/dual/socp against unconstrained
base: ../experiments/tri_arm_capped.yaml
set:
  arms.all.power_cap: 1000.0
grid:
  arms.a1.power_cap: [2000, 315, 150, 60, 20, 5]
  distributor.method: [paper, dual, socp]
baseline:
  distributor.method: unconstrained
series: true
record: false
