# cart3_force.yaml under the stochastic MPC of chapter 4 (smpc-ppi): the design uses only the
# mean and covariance of the force d (σ_d = 0.2 N); w = E d, so Cov[w] = E Σ_d Eᵀ is singular.
# It is never inverted: the Chebyshev set is built on d, E·E(Σ_d, μ_d, q/ε) with q = 1.
# Simulation draws d from a Gaussian truncated to |d| <= 0.6 N (the set of d).
# Chance constraints: the state constraints at risk 0.1; the input limit |u| <= 5 stays HARD
# (no input_risk given): R_u is RPI for every d in the set, so u ∈ U always.
version: 1
name: cart3-force-ppi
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
  distribution:
    type: moments
    mean: [0]
    cov: [[0.04]]
    sample_as: {type: truncated_gaussian, mean: [0], cov: [[0.04]]}
cost:
  Q: {diag: [10, 1, 0.01]}
  R: 0.1
horizon: 10
controller:
  method: smpc-ppi
  chance: {state_risk: 0.1}
simulation:
  x0: [0.6, 0, 0]
  steps: 100
  runs: 500
  seed: 0
