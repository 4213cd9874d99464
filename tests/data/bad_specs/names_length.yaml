version: 1
name: names-length
system: {A: [[1, 1], [0, 1]], B: [[0.5], [1]]}
constraints:
  state: {box: {lower: [-5, -5], upper: [5, 5]}}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
names: {states: [position], inputs: [force]}
units: {states: [m, m/s], inputs: [N, N]}
