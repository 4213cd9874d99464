# A user's own 4-state, 2-input system: the lateral dynamics of a car at 20 m/s (linear
# bicycle model), steered by the front-wheel angle and a differential-braking yaw moment,
# ZOH-discretized at 20 Hz.
#   states: lateral offset e_y [m], lateral velocity v_y [m/s], heading error psi [rad],
#           yaw rate r [rad/s];  inputs: steering angle delta [rad], yaw moment M_z [kN m]
#   m = 1500 kg, I_z = 2500 kg m², l_f = 1.2 m, l_r = 1.6 m, C_f = C_r = 80 kN/rad, v_x = 20 m/s:
#   ė_y = v_y + v_x psi
#   v̇_y = −(C_f + C_r)/(m v_x) v_y + (−(C_f l_f − C_r l_r)/(m v_x) − v_x) r + C_f/m delta
#   ψ̇ = r
#   ṙ = −(C_f l_f − C_r l_r)/(I_z v_x) v_y − (C_f l_f² + C_r l_r²)/(I_z v_x) r
#        + C_f l_f/I_z delta + M_z/I_z
# Constraints |e_y| ≤ 1, |v_y| ≤ 2, |psi| ≤ 0.3, |r| ≤ 1; |delta| ≤ 0.1, |M_z| ≤ 5.
version: 1
name: vehicle_lateral
system:
  Ac: [[0, 1, 20, 0], [0, -5.333333333333333, 0, -18.933333333333334], [0, 0, 0, 1],
       [0, 0.64, 0, -6.4]]
  Bc: [[0, 0], [53.333333333333336, 0], [0, 0], [38.4, 0.4]]
  dt: 0.05
  discretization: zoh
constraints:
  state: {box: {lower: [-1, -2, -0.3, -1], upper: [1, 2, 0.3, 1]}}
  input: {box: {lower: [-0.1, -5], upper: [0.1, 5]}}
disturbance:
  set: {box: {lower: [-0.005, -0.02, -0.001, -0.01], upper: [0.005, 0.02, 0.001, 0.01]}}
  distribution: {type: uniform}
cost:
  Q: {diag: [1, 0.1, 1, 0.1]}
  R: {diag: [10, 0.01]}
  P: lqr
feedback:
  K: lqr
names: {states: [e_y, v_y, psi, r], inputs: [delta, M_z]}
units: {states: [m, m/s, rad, rad/s], inputs: [rad, kN m]}
horizon: 5
controller:
  method: tube-tvcs
simulation:
  x0: [0.8, 0, 0, 0]
  steps: 60
  runs: 200
  seed: 0
