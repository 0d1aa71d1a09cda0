# A circle in the x-y plane leaves the x-z plane of the planar scene.
name: planar_scene_non_planar_trajectory
scene: ../../../models/planar_3arm.xml
duration: 1.0
trajectory:
  type: circle
  radius: 0.02
  period: 2.0
  plane: xy
