# Thesis Example 3.1 (the double integrator) with stochastic output feedback for smpc-prs
# (issue 21): y = x1 + v, w and v Gaussian truncated to boxes (smpc-prs needs bounded w:
# its X_f and hard inputs are robust). The true state one step ahead is
# x⁺ = A x̂ + B u + A e + w: e = x − x̂ lies in the certified RPI set E (robust, as for the
# tubes), w is the one stochastic step (its χ² PRS R_p); the x̂-system
# x̂⁺ = A x̂ + B u + L (C e + v) carries the robust part with W̄ = L (CE ⊕ V)
# (docs/smpc_prs.md, "Output feedback"). L: the Kalman gain.
version: 1
name: ex31-prs-output-feedback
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
  distribution: {type: truncated_gaussian, mean: [0, 0], cov: [[0.001, 0], [0, 0.001]]}
measurement:
  C: [[1, 0]]
  noise:
    set: {box: {lower: [-0.1], upper: [0.1]}}
    distribution: {type: truncated_gaussian, mean: [0], cov: [[0.001]]}
cost:
  Q: {eye: 2, scale: 1}
  R: 10
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: smpc-prs
  chance: {state_risk: 0.2}
simulation:
  x0: [-8, 0]
  steps: 40
  runs: 1000
  seed: 0
