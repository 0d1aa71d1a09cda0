# An empty output folder would write summary.json and run.mcap into the working directory.
name: empty_out
scene: ../../../models/tri_arm.xml
duration: 1.0
record:
  out: ""
