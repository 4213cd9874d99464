# The ch. 7 double integrator (configs/thesis/ch7_mwps_double_integrator.yaml, thesis §7.6)
# certified over a set of initial states instead of the one point x0 = [-8, 0]: every
# mission draws its own x0 uniformly from the box [-8.5, -7.5] x [-0.5, 0.5] (from its own
# seeded stream, so the missions stay i.i.d. and the certificate is about
#   MWPS = E_{x0 ~ U(box)} P[x_1..x_11 in S | x0]).
# `umpc design` checks the box inside the safe set (support values, margin >= 0) and the
# online problem feasible at its 4 vertices (its feasible set is convex, so on all of it).
version: 1
name: mwps-double-integrator-x0-box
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
  mission: {length: 11, S0: 0.98, gamma: 0.99, beta: 1.0e-6}
simulation:
  x0: {uniform: {box: {lower: [-8.5, -0.5], upper: [-7.5, 0.5]}}}
  steps: 11
  runs: 100000
  seed: 0
