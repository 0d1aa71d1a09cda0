object_wrench: [0.0, 9.81, 0.0]
arms:
  - name: left
    jacobian: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    bias: [0.0, .nan, 0.0]
