# The smallest useful study, for tests and CI: two capped methods at two caps on a1, 0.2 s
# each; the unconstrained twin of each cap is added as the baseline (6 points in all).
description: smoke test of coload sweep (tri_arm_capped, 0.2 s per point)
base: ../experiments/tri_arm_capped.yaml
set:
  duration: 0.2
grid:
  distributor.method: [dual, socp]
  arms.a1.power_cap: [300, 330]
