version: 1
name: horizon-too-long
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
cost:
  Q: {eye: 2}
  R: 1
horizon: 1000000
controller: {method: nominal}
