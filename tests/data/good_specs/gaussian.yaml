version: 1
name: gaussian
system: {A: [[1, 0.1], [0, 1]], B: [[0], [0.1]]}
constraints:
  state: {ball: {norm: inf, radius: 5}}
disturbance:
  distribution: {type: gaussian, mean: [0, 0], cov: [[0.01, 0.002], [0.002, 0.01]]}
cost: {Q: {eye: 2}, R: 1}
horizon: 4
controller: {method: smpc-prs, chance: {state_risk: 0.1}}
