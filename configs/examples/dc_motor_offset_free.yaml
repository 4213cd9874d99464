# The DC motor of dc_motor_tracking.yaml under nominal MPC for tracking with offset-free
# action (issue 21): the estimator carries an integrating input disturbance d⁺ = d
# (B_d = B), and the target calculation steers to the steady state of A x + B u + B d̂.
# A load torque, friction or a gain error of the real motor (a plant callable in the API,
# benchmarks/offset_free.py) then leaves no steady offset of the angle.
version: 1
name: dc-motor-offset-free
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
