# Thesis Example 3.1 (the double integrator of configs/thesis/ch3_ex1_double_integrator.yaml)
# with output feedback (issue 21): only the position is measured, y = x1 + v, |v| ≤ 0.1.
# The estimation error e = x − x̂ lives in a certified RPI set E of A − LC under
# W ⊕ (−L V); the method designs for the estimate x̂ with disturbance L C E ⊕ L V and the
# state constraints tightened by E (Mayne, Raković, Findeisen, Allgöwer, Automatica 2006),
# so the true state satisfies them. L: the steady-state Kalman gain (feedback.L overrides).
version: 1
name: ex31-output-feedback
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
measurement:
  C: [[1, 0]]
  noise:
    set: {box: {lower: [-0.1], upper: [0.1]}}
    distribution: {type: uniform}
cost:
  Q: {eye: 2, scale: 1}
  # R = 10, not the 0.01 of Ex. 3.1: the tube of the x̂-system has the disturbance
  # W̄ = L (CE ⊕ V), about 9× W along x₁; the LQR gain of R = 0.01 would need |K e| up to
  # 1.67 > 1 on the input alone, that of R = 10 needs 0.81
  R: 10
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: tube-tvcs
simulation:
  x0: [10, 0]
  steps: 20
  runs: 1000
  seed: 0
