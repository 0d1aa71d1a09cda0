# The smallest valid experiment: hold the tri_arm box still.
name: minimal
scene: ../../../models/tri_arm.xml
duration: 0.05
record:
  mcap: false
