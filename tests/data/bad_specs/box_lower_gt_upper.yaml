version: 1
name: box-order
system:
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  state:
    box:
      lower: [-5, 3]
      upper: [5, 2]
  input: {box: {lower: [-1], upper: [1]}}
cost: {Q: {eye: 2}, R: 1}
horizon: 10
controller: {method: nominal}
