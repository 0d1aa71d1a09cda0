# `durations` is a typo of `duration`.
name: unknown_top_level_key
scene: ../../../models/tri_arm.xml
duration: 1.0
durations: 2.0
