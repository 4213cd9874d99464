# smpc-prs (thesis ch. 5, RECONSTRUCTED: the chapter is not in the thesis text; see
# docs/smpc_prs.md). An example of our choosing, not the thesis's (its data are unknown):
# the DC-DC converter of ch. 4 (corrected A, papers.md §4.2) with the bounded, truncated
# Gaussian disturbance and the constraints of Kerz et al. 2023 (papers.md §4.2):
# ||w||_inf <= 0.1 and sigma = 0.04 (half of Kerz et al.'s 0.2 and 0.08: with 0.2, x0 = [2, 3]
# is infeasible and X_f is thin), X = {|x1| <= 2, |x2| <= 3}, hard |u| <= 1, state risk 0.2.
version: 1
name: ch5-prs-dcdc
system:
  A: [[1, 0.0075], [-0.143, 0.996]]
  B: [[4.798], [0.115]]
constraints:
  state: {box: {lower: [-2, -3], upper: [2, 3]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-0.1, -0.1], upper: [0.1, 0.1]}}
  distribution: {type: truncated_gaussian, mean: [0, 0], cov: {eye: 2, scale: 0.0016}}
cost:
  Q: {diag: [1, 10]}
  R: 1
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: smpc-prs
  chance: {state_risk: 0.2}
simulation:
  x0: [1.5, 2.5]
  steps: 25
  runs: 1000
  seed: 0
