# A 2-state mission-wide chance-constrained example (not in the thesis): a sampled double
# integrator (position, velocity; dt = 0.2) asked to park at position 0.9 inside the box
# S = [-1, 1]^2 with Gaussian noise on both states. From x0 = (0.3, 0) the unconstrained
# optimum has MWPS ~ 0.63 over N = 10 steps; MWPS >= 0.9 binds.
version: 1
name: ch6-2d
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
  P: {diag: [1, 0.1]}
  x_ref: [0.9, 0]
horizon: 10
controller:
  method: mwcc-dp
  mission: {length: 10, risk: 0.1}
  # 41 x 41 states x 11 inputs: the occupation LP would have ~100k variables, above the
  # design's LP limit (40k), so the Lagrangian mixture (optimal by strong duality) is the
  # `lp` policy; the policies are re-evaluated on an 82 x 82 grid (refine = 2).
  grid: {states: 41, inputs: 11}
simulation:
  x0: [0.3, 0]
  steps: 10
  runs: 100000
  seed: 0
