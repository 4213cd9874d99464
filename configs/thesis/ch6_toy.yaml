# Thesis §6.5 toy example (Wang 2024, ch. 6): s+ = s + a + w on S = [-1, 1], N = 2.
# The thesis leaves the initial state s0 = s̄ open; s0 = 0.95 (near the boundary) is used.
# The density written in §6.5 has exponent -(.)^2/0.002, which does not match the stated
# variance 1e-4 (sigma = 0.01 gives -(.)^2/0.0002; papers.md §8.4); the stated variance is used.
# Closed form: a0 = a1 = -0.1 (saturated) is optimal and the MWCC is slack, so
# J* = 0.95^2 + 0.01 + (0.85^2 + 1e-4) + 0.01 + (0.75^2 + 1e-4) + 1e-4 = 2.2078, MWPS ~ 1.
version: 1
name: ch6-toy
system:
  A: 1
  B: 1
constraints:
  state: {box: {lower: [-1], upper: [1]}}
  input: {box: {lower: [-0.1], upper: [0.1]}}
disturbance:
  distribution: {type: gaussian, mean: [0], cov: 1.0e-4}
cost:
  Q: 1            # l(s, a) = s^2 + a^2
  R: 1
  P: 1            # l_N(s) = s^2
horizon: 2
controller:
  method: mwcc-dp
  mission: {length: 2, risk: 0.1}               # MWPS >= 0.9
  grid: {states: 1101, inputs: 21, margin: 0.16}  # h = 0.0021 = sigma/4.7
simulation:
  x0: [0.95]
  steps: 2
  runs: 100000
  seed: 0
