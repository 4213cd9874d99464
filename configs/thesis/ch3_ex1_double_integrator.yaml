# Thesis Example 3.1 (§3.5.2): the constrained double integrator of Mayne, Seron and
# Raković (Automatica 2005) with the thesis's state set X = {‖x‖∞ ≤ 100, x₂ ≤ 2}.
# Data: ../shared/reference/papers.md §2. K and P from the unconstrained LQR (DARE).
version: 1
name: ch3-ex1-double-integrator
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state:
    polytope:
      A: [[1, 0], [-1, 0], [0, 1], [0, -1], [0, 1]]
      b: [100, 100, 100, 100, 2]
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-0.1, -0.1], upper: [0.1, 0.1]}}
  distribution: {type: uniform}
cost:
  Q: {eye: 2, scale: 1}
  R: 0.01
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: tube-tvcs
  mrpi_epsilon: 1.0e-4      # X_O / S: ε-outer approximation of the minimal RPI set
simulation:
  x0: [48.5, -8.4]
  steps: 20
  runs: 1000
  seed: 0
