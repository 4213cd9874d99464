version: 1
name: zoh-overflow
system:
  Ac: [[0, 1], [2, 0]]
  Bc: [[0], [1]]
  dt: 1.0e6
  discretization: zoh
constraints:
  input: {box: {lower: [-1], upper: [1]}}
cost:
  Q: {eye: 2}
  R: 1
horizon: 10
controller: {method: nominal}
