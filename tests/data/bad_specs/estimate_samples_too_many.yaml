version: 1
name: estimate-samples-too-many
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state: {box: {lower: [-10, -2], upper: [2, 2]}}
disturbance:
  distribution: {type: gaussian, mean: [0, 0], cov: {eye: 2, scale: 0.04}}
cost:
  Q: {eye: 2, scale: 1}
  R: 0.1
  P: lqr
feedback:
  K: lqr
horizon: 11
controller:
  method: smpc-mwps
  mission: {estimate_samples: 1000000000, length: 11, S0: 0.98, gamma: 0.99, beta: 1.0e-6}
simulation:
  x0: [-8, 0]
  steps: 11
  runs: 100000
  seed: 0
