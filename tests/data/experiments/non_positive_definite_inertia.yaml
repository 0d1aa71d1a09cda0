# ixy = 0.5 is larger than the diagonal allows: not positive definite.
name: non_positive_definite_inertia
scene: ../../../models/tri_arm.xml
duration: 1.0
object:
  mass: 2.0
  inertia: [0.02, 0.02, 0.03, 0.5, 0.0, 0.0]
