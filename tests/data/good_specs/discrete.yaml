version: 1
name: mayne2005-double-integrator
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state: {box: {lower: [-100, -100], upper: [100, 2]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-0.1, -0.1], upper: [0.1, 0.1]}}
  distribution: {type: uniform}
cost:
  Q: [[1, 0], [0, 1]]
  R: [[0.01]]
  P: lqr
feedback:
  K: lqr
  K_f: lqr
horizon: 10
controller:
  method: tube-rigid        # K_f: the terminal feedback of Z_f
simulation:
  x0: [48.5, -8.4]
  steps: 20
  runs: 1000
  seed: 0
