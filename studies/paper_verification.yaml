# The paper's own request ("verified on various trajectories of multi-robot systems"): its
# active-set algorithm (`paper`, (40)-(49) of THEORY.md) on the tri_arm box with a binding
# cap on a1 (150 (N m)^2; a0 and a2 at 2000), on a circle, a Lissajous figure, a waypoint path
# and 20 seeded random minimum-jerk waypoint paths (6 waypoints within 5 cm and 0.15 rad of
# the start), each paired with `dual` at the same point (the baseline). Both solve the same
# convex problem, so they must reach the same optimum on every step: the report's section
# "Methods at the same point" gives the largest per-tick difference of every arm's power and
# of the total energy, and the paired table's cost is the energy difference.
#
# The trajectory and the seed are zipped (position i of both lists makes one trajectory; the
# seed draws the random waypoints and does nothing to the first three).
# 23 trajectories x 2 methods = 46 points.
description: the paper's algorithm against dual on circle, Lissajous, waypoints and 20 random paths
base: ../experiments/tri_arm_capped.yaml
set:
  duration: 8.0
  arms.a1.power_cap: 150.0
grid:
  distributor.method: [paper, dual]
zip:
  seed: [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
  trajectory:
    - {type: circle, radius: 0.05, period: 4.0, plane: xy, ramp: 2.0, orientation: {axis: [0, 0, 1], amplitude_deg: 5.0, period: 4.0}}
    - {type: lissajous, amplitude: [0.04, 0.04, 0.03], frequency_hz: [0.25, 0.5, 0.25], phase_deg: [0, 0, 90], ramp: 2.0, orientation: {axis: [1, 0, 0], amplitude_deg: 4.0, period: 4.0}}
    - {type: waypoints, waypoints: [{time: 1.5, position: [0.0, 0.0, 0.06]}, {time: 3.0, position: [0.04, 0.03, 0.06], rotation_deg: [0.0, 0.0, 10.0]}, {time: 4.5, position: [0.0, 0.0, 0.0], rotation_deg: [4.0, 0.0, 0.0]}, {time: 6.0}]}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
    - {type: random_waypoints, count: 6, segment_time: 1.0, radius: 0.05, rotation: 0.15}
baseline:
  distributor.method: dual
series: true
record: false
