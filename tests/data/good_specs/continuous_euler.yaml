# double integrator in continuous time, Euler discretization; shorthands and 1.2 numbers
version: 1
name: di-euler
system:
  Ac: [[0, 1], [0, 0]]
  Bc: [[0], [1]]
  dt: 1e-1
  discretization: euler
constraints:
  state: {box: {lower: [-.inf, -5], upper: [.inf, 5]}}
  input: {ball: {norm: inf, radius: 2}}
disturbance:
  set: {ball: {norm: 2, radius: 0.05}}
  distribution: {type: truncated_gaussian, mean: [0, 0], cov: {eye: 2, scale: 1e-3}}
cost:
  Q: {diag: [1, 0.1]}
  R: 0.01
horizon: 010
controller:
  method: smpc-ppi
  chance: {state_risk: 0.2, input_risk: 0.2}
  normals: 66
