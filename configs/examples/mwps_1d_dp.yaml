# The same 1-D mission under the exact DP/LP optimum (mwcc-dp, thesis ch. 6) and under the
# scenario SMPC of chapter 7 (mwps_1d_scenario.yaml): s+ = s + a + w, w ~ N(0, 0.1²),
# safe set S = [-1, 0.3] (asymmetric: the regulator's pull to 0 is not safe enough),
# l = s² + a², N = 10, MWPS ≥ 0.98. The input box [-1, 1] is only the DP's input grid
# (never active here: |a| stays below 0.7); smpc-mwps has no input constraints.
version: 1
name: mwps-1d-dp
system: {A: 1, B: 1}
constraints:
  state: {box: {lower: [-1], upper: [0.3]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  distribution: {type: gaussian, mean: [0], cov: 0.01}
cost: {Q: 1, R: 1, P: lqr}
horizon: 10
controller:
  method: mwcc-dp
  mission: {length: 10, risk: 0.02}
  grid: {states: 261, inputs: 41}
simulation: {x0: [0.0], steps: 10, runs: 20000, seed: 0}
