# smpc-mwps (thesis ch. 7, §7.6): scenario-based shrinking-horizon SMPC with a mission-wide
# probability of safety. Safe set C s + c <= 0 with C = [I; -I], c = [-2, -2, -10, -2],
# i.e. s in [-10, 2] x [-2, 2]; no input constraints in the thesis. K and Q_N = P are the
# DLQR solution (printed to 4 digits in the thesis; `lqr` reproduces them).
# S = S0 * 0.99^10 = 0.8863 (Corollary 7.1). The thesis reports 99.88 % mission success
# over 10^5 missions.
version: 1
name: ch7-mwps-double-integrator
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
  x0: [-8, 0]
  steps: 11
  runs: 100000
  seed: 0
