# A DC motor moved between two angles: setpoint tracking with guarantees (issue 20).
# Angle θ [rad] and speed ω [rad/s]; the normalized voltage u drives ω' = (−ω + k u)/τ.
# `reference.r` is the angle to hold; simulation.reference moves it from 1 rad to −0.5 rad
# at step 100. The robust tube MPC for tracking (Limon et al. 2010) keeps every run
# feasible and inside the constraints through the change.
version: 1
name: dc-motor-tracking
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
horizon: 15
controller:
  method: tube-rigid
reference:
  r: [1.0]
  outputs: [angle]
simulation:
  x0: [0, 0]
  steps: 200
  runs: 100
  seed: 0
  reference:
    - {step: 0, r: [1.0]}
    - {step: 100, r: [-0.5]}
names: {states: [angle, speed], inputs: [voltage]}
units: {states: [rad, rad/s], inputs: [""]}
