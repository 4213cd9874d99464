# The 3-state cart of cart3.yaml with a force disturbance on one channel (issue #10):
# w = E d, d a force [N] acting on the mass, |d| <= 0.2 N. W = E D is a segment in R^3
# (flat), which `disturbance.input` allows: the assumptions are checked on d.
#   ṗ = v,  v̇ = (−k p − c v + F + d)/m,  Ḟ = (u − F)/τ    (m = 1 kg, k = 2, c = 0.5, τ = 0.1 s)
# E is the effect on x⁺ of d held constant over one period: the zero-order hold of
# [0, 1/m, 0]ᵀ at dt = 0.05 s, i.e. the B-block of expm([[Ac, Bd], [0, 0]] dt).
# E always enters the discrete-time model x⁺ = A x + B u + E d, also for Ac/Bc systems.
version: 1
name: cart3-force
system:
  Ac: [[0, 1, 0], [-2, -0.5, 1], [0, 0, -10]]
  Bc: [[0], [0], [10]]
  dt: 0.05
  discretization: zoh
names: {states: [position, velocity, actuator force], inputs: [force command]}
units: {states: [m, m/s, N], inputs: [N]}
constraints:
  state:                     # |p| <= 1, |v| <= 1.5 (the actuator force is not constrained)
    polytope: {A: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], b: [1, 1, 1.5, 1.5]}
  input: {box: {lower: [-5], upper: [5]}}
disturbance:
  input: [[0.00123913], [0.04933904], [0]]
  set: {box: {lower: [-0.2], upper: [0.2]}}     # the set of d [N]
  distribution: {type: uniform}
cost:
  Q: {diag: [10, 1, 0.01]}
  R: 0.1
horizon: 10
controller:
  method: tube-tvcs
simulation:
  x0: [0.6, 0, 0]
  steps: 100
  runs: 500
  seed: 0
