# Thesis Example 3.2 (§3.5.2): the COMPleib AC9 transport-aircraft model (n = 10, m = 4),
# Euler-discretized with T = 0.5 s (A = I + T·Ac has eigenvalues −24 and −9: the discrete
# open loop is strongly unstable). Y = 500·B∞¹⁰ × 50·B∞⁴, W = B₂¹⁰, Q = 100 I, R = I, N = 20.
# Matrices: ../shared/reference/papers.md §3 (COMPleib v1.1, block 'AC9').
version: 1
name: ch3-ex2-ac9
system:
  Ac:
    - [-0.01365, 0.17800, 0.00017, -0.56100, -0.03726, 0, 0.01365, -0.01311, 0, -1]
    - [-0.01516, -0.75200, 1.00100, 0.00127, -0.06311, 0, 0.01516, 0.05536, 0, 0]
    - [0.00107, 0.07896, -0.87250, 0, -3.39900, 0, -0.00107, -0.00581, 0, 0]
    - [0, 0, 1, 0, 0, 0, 0, 0, 0, 0]
    - [0, 0, 0, 0, -20.0, 10.72, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0, -50, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0, 0, -0.44470, 0, 0, 0]
    - [0, 0, 0, 0, 0, 0, 0, -0.44470, 0.00440, 0]
    - [0, 0, 0, 0, 0, 0, 0, -0.00440, -0.44470, 0]
    - [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
  Bc:
    - [0, 0, 0, 0]
    - [0, 0, 0, 0]
    - [0, 0, 0, 0]
    - [0, 0, 0, 0]
    - [0, 0, 0, 0]
    - [50, 0, 0, 0]
    - [0, 0.9431, 0, 0]
    - [0, 0, 1.155, 0]
    - [0, 0, -48.82, 0]
    - [0, 0, 0, 1]
  dt: 0.5
  discretization: euler
constraints:
  state: {ball: {norm: inf, radius: 500}}
  input: {ball: {norm: inf, radius: 50}}
disturbance:
  set: {ball: {norm: 2, radius: 1}}
  distribution: {type: uniform}
cost:
  Q: {eye: 10, scale: 100}
  R: {eye: 4, scale: 1}
  P: lqr
feedback:
  K: lqr
horizon: 20
controller:
  method: tube-tvcs
simulation:
  x0: [8, 50, 50, 100, 7, 15, 100, 2, 100, 50]
  steps: 20
  runs: 20
  seed: 0
