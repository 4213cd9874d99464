version: 1
name: origin-outside
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  input: {box: {lower: [-1], upper: [1]}}
  mixed:
    C: [[1, 0], [0, 1]]
    D: [[0], [1]]
    b: [1, -2]
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
