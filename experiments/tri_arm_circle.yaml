# The default demo: three 6-joint arms carry a 2 kg box round a horizontal circle while it
# rocks about the vertical axis. Minimum-power distribution (dual), no caps bind.
name: tri_arm_circle
description: Three UR5e-class arms carry a 2 kg box round a 5 cm circle (4 s period) while it yaws +-5 deg.
scene: ../models/tri_arm.xml
duration: 10.0
timestep: 0.001
seed: 1
arms:
  all:
    power_cap: 2000.0
trajectory:
  type: circle
  radius: 0.05
  period: 4.0
  plane: xy
  ramp: 2.0
  orientation:
    axis: [0, 0, 1]
    amplitude_deg: 5.0
    period: 4.0
distributor:
  method: dual
control:
  model: native
  feedback:
    position: {kp: 400.0, kd: 40.0}
    orientation: {kp: 400.0, kd: 40.0}
record:
  rate_hz: 100
  visual_rate_hz: 60
