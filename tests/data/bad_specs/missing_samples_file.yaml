version: 1
name: missing-samples
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  distribution: {type: samples, file: does_not_exist.npy}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
