# W = [-1, 1]²: the minimal RPI set X_O is not inside X_0 = {x : (x, Kx) ∈ Y}, so (3.16) fails and X_f is empty.
version: 1
name: huge-disturbance
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state: {box: {lower: [-100, -100], upper: [100, 2]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-1, -1], upper: [1, 1]}}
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
