# Thesis ch. 4, §4.5: DC-DC converter, robustifying MPC with a polytopic PPI set (smpc-ppi).
# The A printed in the thesis, [[1, 0.075], [-1.43, 0.996]], is a typo: its off-diagonal
# entries are 10x too large (papers.md §4.2). With the corrected A below, DLQR for
# (A, B, Q, R) gives exactly the printed K and P; with the printed A, rho(A + BK) = 1.78
# (see ch4_dcdc_printed_A.yaml).
version: 1
name: ch4-dcdc
system:
  A: [[1, 0.0075], [-0.143, 0.996]]
  B: [[4.798], [0.115]]
constraints:
  state: {box: {lower: [-2, -3], upper: [2, 3]}}
  input: {box: {lower: [-0.4], upper: [0.4]}}
disturbance:
  # (4.31): only the first two moments are known to the design; the simulation draws
  # Gaussian w with these moments, as in the thesis's Fig. 4.1.
  distribution:
    type: moments
    mean: [0.005, 0.005]
    cov: {eye: 2, scale: 1.0e-4}
    sample_as: {type: gaussian, mean: [0.005, 0.005], cov: {eye: 2, scale: 1.0e-4}}
cost:
  Q: {diag: [1, 10]}
  R: 1
  P: [[1.9074, -5.0562], [-5.0562, 39.5448]]   # as printed (DLQR of the corrected A)
feedback:
  K: [[-0.2858, 0.4910]]                       # as printed, K = K_f
  K_f: [[-0.2858, 0.4910]]
horizon: 10
controller:
  method: smpc-ppi
  chance: {state_risk: 0.2, input_risk: 0.2}
  normals: 66
simulation:
  x0: [2.6, 3.2]          # outside X; (4.24) constrains z only for t >= 1 (papers.md §8.6)
  steps: 25
  runs: 10000
  seed: 0
