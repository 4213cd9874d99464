# See mwps_1d_dp.yaml: the same mission under smpc-mwps (Algorithm 2, S0 = 0.98, γ = 1).
version: 1
name: mwps-1d-scenario
system: {A: 1, B: 1}
constraints:
  state: {box: {lower: [-1], upper: [0.3]}}
disturbance:
  distribution: {type: gaussian, mean: [0], cov: 0.01}
cost: {Q: 1, R: 1, P: lqr}
horizon: 10
controller:
  method: smpc-mwps
  mission: {length: 10, S0: 0.98, gamma: 1.0, beta: 1.0e-6}
simulation: {x0: [0.0], steps: 10, runs: 20000, seed: 0}
