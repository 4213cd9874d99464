# cart3_force.yaml under the stochastic MPC of chapter 5 (smpc-prs): the force d is a
# Gaussian (σ_d = 0.2 N) truncated to |d| <= 0.6 N; w = E d. The probabilistic reachable
# set is the Gaussian quantile ellipsoid of d (q = 1 degree of freedom), mapped by E:
# Cov[w] = E Σ_d Eᵀ is singular and never inverted.
# Chance constraints: the state constraints at risk 0.1 (state_risk); the input limit
# |u| <= 5 stays HARD (no input_risk: inputs are hard by default in smpc-ppi and smpc-prs).
version: 1
name: cart3-force-smpc
system:
  Ac: [[0, 1, 0], [-2, -0.5, 1], [0, 0, -10]]
  Bc: [[0], [0], [10]]
  dt: 0.05
  discretization: zoh
names: {states: [position, velocity, actuator force], inputs: [force command]}
units: {states: [m, m/s, N], inputs: [N]}
constraints:
  state:
    polytope: {A: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], b: [1, 1, 1.5, 1.5]}
  input: {box: {lower: [-5], upper: [5]}}
disturbance:
  input: [[0.00123913], [0.04933904], [0]]
  set: {box: {lower: [-0.6], upper: [0.6]}}
  distribution: {type: truncated_gaussian, mean: [0], cov: [[0.04]]}   # σ_d = 0.2 N
cost:
  Q: {diag: [10, 1, 0.01]}
  R: 0.1
horizon: 10
controller:
  method: smpc-prs
  chance: {state_risk: 0.1}
simulation:
  x0: [0.6, 0, 0]
  steps: 100
  runs: 500
  seed: 0
