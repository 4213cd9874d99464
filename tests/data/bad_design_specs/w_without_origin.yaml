# W = [0.05, 0.1]² does not contain the origin (Assumption 3.1: W a proper C-set).
version: 1
name: w-not-around-origin
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state: {box: {lower: [-100, -100], upper: [100, 2]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [0.05, 0.05], upper: [0.1, 0.1]}}
  distribution: {type: uniform}
cost:
  Q: {eye: 2, scale: 1}
  R: 0.01
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: tube-tvcs
simulation:
  x0: [1, 0]
  steps: 5
  runs: 5
  seed: 0
