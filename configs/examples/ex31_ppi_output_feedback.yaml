# Thesis Example 3.1 (the double integrator) with stochastic output feedback (issue 21):
# only the position is measured, y = x1 + v, and w and v are Gaussian (unbounded). smpc-ppi
# bounds the stacked error ξ = (e, x̂ − z), e = x − x̂, of ξ⁺ = Φ ξ + Γ (w, v) with
# Φ = [[A − LC, 0], [LC, A + BK]] by its probabilistic invariant sets (ch. 4, Chebyshev on
# (w, v)); the chance constraints hold for the TRUE x = z + e + (x̂ − z) and
# u = v + K (x̂ − z) (docs/choosing-a-method.md, "Output feedback"). L: the Kalman gain.
version: 1
name: ex31-ppi-output-feedback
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
  distribution: {type: gaussian, mean: [0, 0], cov: [[0.001, 0], [0, 0.001]]}
measurement:
  C: [[1, 0]]
  noise:
    distribution: {type: gaussian, mean: [0], cov: [[0.001]]}
cost:
  Q: {eye: 2, scale: 1}
  # R = 10 as in ex31_output_feedback.yaml: the stacked error moves u by K (x̂ − z)
  R: 10
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: smpc-ppi
  chance: {state_risk: 0.2, input_risk: 0.2}
simulation:
  x0: [-8, 0]
  steps: 40
  runs: 1000
  seed: 0
