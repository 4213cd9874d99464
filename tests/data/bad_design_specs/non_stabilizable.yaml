# (A, B) not stabilizable: the mode λ = 2 of x₁ is unstable and not actuated.
version: 1
name: non-stabilizable
system:
  A: [[2, 0], [0, 0.5]]
  B: [[0], [1]]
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
simulation:
  x0: [1, 0]
  steps: 5
  runs: 5
  seed: 0
