# dc_motor_offset_free.yaml with the angle measured through noise, y = θ + v, |v| ≤ 0.01
# (issue 21, offset-free with measurement): the one estimator of the loop is that of the
# model augmented with the input disturbance d⁺ = d, reading y (its steady-state Kalman
# gain weighs v by its covariance); the speed is estimated, the target calculation uses
# d̂. The augmented pair (C, [[A, B_d], [0, I]]) is detectable with C = [1 0]
# (rank [[A − I, B_d], [C, 0]] = 3 = n + n_d). benchmarks/offset_free.py --measured.
version: 1
name: dc-motor-offset-free-measured
system:
  Ac: [[0, 1], [0, -2]]        # τ = 0.5 s
  Bc: [[0], [4]]               # k = 2 rad/s per unit of u
  dt: 0.1
  discretization: zoh
constraints:
  state: {box: {lower: [-2, -3], upper: [2, 3]}}
  input: {box: {lower: [-1], upper: [1]}}
disturbance:
  set: {box: {lower: [-0.002, -0.01], upper: [0.002, 0.01]}}
  distribution: {type: uniform}
measurement:
  C: [[1, 0]]
  noise:
    set: {box: {lower: [-0.01], upper: [0.01]}}
    distribution: {type: uniform}
cost:
  Q: {diag: [10, 0.1]}
  R: [[0.1]]
  P: lqr
feedback:
  K: lqr
  offset_free: {disturbance_model: input}
horizon: 15
controller:
  method: nominal
reference:
  r: [1.0]
  outputs: [angle]
simulation:
  x0: [0, 0]
  steps: 400
  runs: 20
  seed: 0
  reference:
    - {step: 0, r: [1.0]}
    - {step: 200, r: [-0.5]}
names: {states: [angle, speed], inputs: [voltage]}
units: {states: [rad, rad/s], inputs: [""]}
