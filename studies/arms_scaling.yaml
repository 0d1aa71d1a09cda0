# How the distribution scales with the number of arms: ring scenes of 3 to 16 arms (an N kg
# disk, 1 kg per arm, on a Lissajous path with a slow roll: experiments/ring8_lift.yaml),
# the capped minimum-power `dual` against the `unconstrained` minimum-power split (the
# baseline, added automatically) and the naive `equal` split (which ignores the caps and the
# arms' power: its energy above the baseline is what an optimiser buys). a0 is capped at
# 300 (N m)^2, under its unconstrained peak of about 470 (N m)^2 at every N (each arm carries
# about 1 kg), the other arms at the base's 3000: the cap binds on a0's peaks and the other
# arms take up its load (capping every arm under its share of a symmetric load would make the
# caps infeasible instead). `equal` ignores the caps.
#
# 6 scenes x 2 methods = 12 points, + 6 unconstrained twins = 18 points.
description: ring scenes of 3 to 16 arms, dual and equal against unconstrained
base: ../experiments/ring8_lift.yaml
set:
  arms.a0.power_cap: 300.0
scene:
  ring: [3, 4, 6, 8, 12, 16]
grid:
  distributor.method: [dual, equal]
baseline:
  distributor.method: unconstrained
series: true
record: false
