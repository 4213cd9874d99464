version: 1
name: malformed
system:
  A: [[1, 1], [0, 1]
  B: [[0.5], [1]]
