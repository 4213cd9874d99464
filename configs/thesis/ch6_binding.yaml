# Chapter 6 dynamics with a target near the boundary, so that the mission-wide chance
# constraint binds: s+ = s + a + w, a in [-0.1, 0.1], w ~ N(0, 0.01), S = [-1, 1],
# l = (s - 0.9)^2 + a^2, l_N = (s - 0.9)^2, N = 10, MWPS >= 0.9.
# From s0 = 0.5 the unconstrained optimum has MWPS ~ 0.40; the constrained optimum keeps
# MWPS = 0.9 at a higher cost (see tests/methods/test_mwcc_dp.py).
version: 1
name: ch6-binding
system:
  A: 1
  B: 1
constraints:
  state: {box: {lower: [-1], upper: [1]}}
  input: {box: {lower: [-0.1], upper: [0.1]}}
disturbance:
  distribution: {type: gaussian, mean: [0], cov: 0.01}
cost:
  Q: 1
  R: 1
  P: 1
  x_ref: [0.9]
horizon: 10
controller:
  method: mwcc-dp
  mission: {length: 10, risk: 0.1}
  grid: {states: 151, inputs: 21}     # margin: default (one step's reach from S)
simulation:
  x0: [0.5]
  steps: 10
  runs: 100000
  seed: 0
