# The scene names a folder (the models folder), not an MJCF file.
name: scene_folder
scene: ../../../models
duration: 1.0
