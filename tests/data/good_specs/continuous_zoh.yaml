version: 1
name: di-zoh
system:
  Ac: [[0, 1], [0, 0]]
  Bc: [[0], [1]]
  dt: 0.5
  discretization: zoh
constraints:
  state: {polytope: {A: [[1, 0], [-1, 0], [0, 1], [0, -1]], b: [10, 10, 3, 3]}}
  input: {vertices: [[-1], [1]]}
disturbance:
  set: {vertices: [[0.1, 0], [-0.1, 0], [0, 0.1], [0, -0.1]]}
  distribution: {type: vertices}
cost:
  Q: {eye: 2}
  R: [[1]]
  P: [[2, 0], [0, 2]]
feedback:
  K: [[-0.5, -1.0]]
horizon: 5
controller:
  method: smpc-mwps
  mission: {length: 11, S0: 0.98, gamma: 0.99, beta: 1.0e-6, sample_bound: campi-garatti}
simulation: {x0: [1, 0], steps: 11, runs: 50, seed: 3}
