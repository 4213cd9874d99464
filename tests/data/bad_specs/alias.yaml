version: 1
name: alias
system:
  A: &a [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
cost: {Q: *a, R: 1}
horizon: 10
controller: {method: nominal}
