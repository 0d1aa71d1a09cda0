# The file asks for `dual`; `--method paper` asks for `paper`, which this file's
# paper_max_arms = 2 refuses on the scene's N = 3 arms: the error must name the flag.
name: paper_by_flag
scene: ../../../models/tri_arm.xml
duration: 1.0
distributor:
  method: dual
  settings: {paper_max_arms: 2}
