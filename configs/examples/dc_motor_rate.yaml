# A DC motor's angle and speed (time constant 0.5 s, gain 2 rad/s per V), sampled at
# dt = 0.1 s, with an actuator that slews at most 0.2 V per step (input-rate limit) and a
# load torque disturbance on the speed. The angle is the output y = θ, limited to |θ| ≤ 1.5
# rad; the speed stays within |ω| ≤ 3 rad/s and the voltage within |u| ≤ 1 V.
#   θ̇ = ω,   ω̇ = (−ω + 2 u)/0.5 + d
# The rate limit and its weight R_delta augment the state to ξ = (θ, ω, u_{k−1}) and the
# input to Δu (core/rate.py): every tube method and nominal design that problem.
version: 1
name: dc-motor-rate
system:
  Ac: [[0, 1], [0, -2]]
  Bc: [[0], [4]]
  dt: 0.1
  discretization: zoh
names: {states: [angle, speed], inputs: [voltage]}
units: {states: [rad, rad/s], inputs: [V]}
outputs: {C: [[1, 0]], names: [angle], units: [rad]}
constraints:
  state: {box: {lower: [-.inf, -3], upper: [.inf, 3]}}
  input: {box: {lower: [-1], upper: [1]}}
  input_rate: {box: {lower: [-0.2], upper: [0.2]}}
  output: {box: {lower: [-1.5], upper: [1.5]}}
disturbance:
  input: [[0.0], [0.1]]
  set: {box: {lower: [-0.2], upper: [0.2]}}
  distribution: {type: uniform}
cost:
  Q: {diag: [10, 0.1]}
  R: 0.1
  R_delta: 1.0
horizon: 15
controller:
  method: tube-tvcs
simulation:
  x0: [1.2, 0]
  u_prev: [0]
  steps: 60
  runs: 200
  seed: 0
