version: 1
name: samples
system: {A: [[1, 1], [0, 1]], B: [[0.5], [1]]}
constraints:
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  distribution: {type: samples, file: w_samples.npy}
cost: {Q: {eye: 2}, R: 1}
horizon: 4
controller: {method: nominal}
