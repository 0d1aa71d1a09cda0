# There is no such scene file.
name: missing_scene
scene: ../../../models/no_such_scene.xml
duration: 1.0
