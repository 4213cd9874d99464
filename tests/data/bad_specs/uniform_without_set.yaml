version: 1
name: uniform-no-set
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  distribution: {type: uniform}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
