version: 1
name: normals-too-many
system:
  A: [[1, 0.0075], [-0.143, 0.996]]
  B: [[4.798], [0.115]]
constraints:
  state: {box: {lower: [-2, -3], upper: [2, 3]}}
  input: {box: {lower: [-0.4], upper: [0.4]}}
disturbance:
  distribution: {type: gaussian, mean: [0.005, 0.005], cov: {eye: 2, scale: 1.0e-4}}
cost:
  Q: {diag: [1, 10]}
  R: 1
horizon: 10
controller: {method: smpc-ppi, normals: 100000000}
