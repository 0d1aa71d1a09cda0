# Eight arms lift an 8 kg disk 10 cm along a Lissajous path with a slow roll.
name: ring8_lift
description: Eight UR5e-class arms on a ring move an 8 kg disk along a Lissajous path with a roll oscillation.
scene: ../models/ring8_arm.xml
duration: 6.0
seed: 1
arms:
  all:
    power_cap: 3000.0
trajectory:
  type: lissajous
  amplitude: [0.04, 0.04, 0.05]
  frequency_hz: [0.25, 0.5, 0.25]
  phase_deg: [0, 0, 90]
  ramp: 2.0
  orientation: {axis: [1, 0, 0], amplitude_deg: 4.0, period: 4.0}
distributor:
  method: dual
