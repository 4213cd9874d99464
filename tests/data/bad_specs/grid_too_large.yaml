version: 1
name: grid-too-large
system:
  A: [[1, 0.2], [0, 1]]
  B: [[0.02], [0.2]]
constraints:
  state: {box: {lower: [-1, -1], upper: [1, 1]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  distribution: {type: gaussian, mean: [0, 0], cov: {diag: [0.0025, 0.0025]}}
cost:
  Q: {diag: [1, 0.1]}
  R: 0.1
horizon: 10
controller:
  method: mwcc-dp
  mission: {length: 10, risk: 0.1}
  grid: {states: 100000, inputs: 11}
