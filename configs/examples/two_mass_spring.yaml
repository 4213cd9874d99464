# Two carts joined by a spring (k = 1 N/m, damper c = 0.1 N·s/m, m1 = m2 = 1 kg).
# The motor pushes cart 1; an unknown force d (|d| <= 0.1 N) pushes cart 2.
#   ṗ1 = v1,  v̇1 = (−k(p1−p2) − c(v1−v2) + u)/m1
#   ṗ2 = v2,  v̇2 = ( k(p1−p2) + c(v1−v2) + d)/m2
# E is the zero-order hold of [0, 0, 0, 1/m2]ᵀ at dt = 0.1 s (d held over one period):
# the B-block of expm([[Ac, e4], [0, 0]] dt). W = E D is a segment in R^4 (flat).
# A 4-state system with a rigid-body mode (A has eigenvalues 1, 1), written by QA as a
# user's own: every tube method designs it and keeps it safe under --disturbance vertices.
version: 1
name: two-mass-spring
system:
  Ac: [[0, 1, 0, 0], [-1, -0.1, 1, 0.1], [0, 0, 0, 1], [1, 0.1, -1, -0.1]]
  Bc: [[0], [1], [0], [0]]
  dt: 0.1
  discretization: zoh
names: {states: [cart 1 position, cart 1 velocity, cart 2 position, cart 2 velocity], inputs: [motor force]}
units: {states: [m, m/s, m, m/s], inputs: [N]}
constraints:
  state:        # |p2| <= 1, |v1|, |v2| <= 1, spring stretch |p1 - p2| <= 0.5
    polytope:
      A: [[0, 0, 1, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1], [0, 0, 0, -1], [1, 0, -1, 0], [-1, 0, 1, 0]]
      b: [1, 1, 1, 1, 1, 1, 0.5, 0.5]
  input: {box: {lower: [-2], upper: [2]}}
disturbance:
  input: [[2.0714411822e-05], [6.6152829167e-04], [4.9792855882e-03], [9.9338471708e-02]]
  set: {box: {lower: [-0.1], upper: [0.1]}}
  distribution: {type: uniform}
cost:
  Q: {diag: [1, 0.1, 10, 0.1]}
  R: 0.1
horizon: 15
controller:
  method: tube-tvcs
simulation:
  x0: [0.5, 0, 0.6, 0]
  steps: 100
  runs: 200
  seed: 0
