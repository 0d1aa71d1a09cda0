# `paper` enumerates 2^N subsets; a limit below the scene's N = 3 is refused before the run.
name: paper_too_many_arms
scene: ../../../models/tri_arm.xml
duration: 1.0
distributor:
  method: paper
  settings: {paper_max_arms: 2}
