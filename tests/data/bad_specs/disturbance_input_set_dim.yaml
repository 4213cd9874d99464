version: 1
name: e-set-dim
system: {A: [[1, 1], [0, 1]], B: [[0.5], [1]]}
constraints:
  state: {box: {lower: [-5, -5], upper: [5, 5]}}
disturbance:
  input: [[0], [1]]
  set: {box: {lower: [-1, -1], upper: [1, 1]}}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: tube-tvcs}
