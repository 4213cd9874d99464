# A user's own 3-state system (issue #10): a mass-spring-damper cart driven through a
# first-order actuator lag, ZOH-discretized at 20 Hz.
#   states: position p [m], velocity v [m/s], actuator force F [N];  input: commanded force u [N]
#   m = 1 kg, spring k = 2 N/m, damper c = 0.5 N s/m, actuator time constant τ = 0.1 s:
#   ṗ = v,  v̇ = (−k p − c v + F)/m,  Ḟ = (u − F)/τ
# Constraints |p| ≤ 1, |v| ≤ 1.5, |u| ≤ 5; W a small box (model error per step).
version: 1
name: cart3
system:
  Ac: [[0, 1, 0], [-2, -0.5, 1], [0, 0, -10]]
  Bc: [[0], [0], [10]]
  dt: 0.05
  discretization: zoh
constraints:
  state:                     # |p| <= 1, |v| <= 1.5 (F is not constrained)
    polytope: {A: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], b: [1, 1, 1.5, 1.5]}
  input: {box: {lower: [-5], upper: [5]}}
disturbance:
  set: {box: {lower: [-0.005, -0.01, -0.05], upper: [0.005, 0.01, 0.05]}}
  distribution: {type: uniform}
cost:
  Q: {diag: [10, 1, 0.01]}
  R: 0.1
  P: lqr
feedback:
  K: lqr
names: {states: [p, v, F], inputs: [u]}
units: {states: [m, m/s, N], inputs: [N]}
horizon: 10
controller:
  method: tube-tvcs
simulation:
  x0: [0.6, 0, 0]
  steps: 100
  runs: 500
  seed: 0
