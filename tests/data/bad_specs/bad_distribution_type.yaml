version: 1
name: bad-dist
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-1, -1], upper: [1, 1]}}
  distribution: {type: gausian, mean: [0, 0], cov: {eye: 2}}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
