# A budget of one iteration for the maximal RPI set (Example 3.1 needs 2): not converged, exit 3.
version: 1
name: budget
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
  Q: {eye: 2, scale: 1}
  R: 0.01
  P: lqr
feedback:
  K: lqr
horizon: 10
controller:
  method: tube-tvcs
  max_iterations: 1
simulation:
  x0: [1, 0]
  steps: 5
  runs: 5
  seed: 0
