# every set form (ellipsoid and 1-norm ball as W) and the moments / gaussian laws
version: 1
name: sets.and_laws
system:
  A: 0.9
  B: 1
constraints:
  state: {ball: {norm: 1, radius: 3, center: [0.5]}}
  input: {box: {lower: -1, upper: 1}}
disturbance:
  set: {ellipsoid: {shape: [[0.04]], center: [0], radius: 1}}
  distribution:
    type: moments
    mean: [0]
    cov: [[0.01]]
    sample_as: {type: uniform}
cost: {Q: 1, R: 1}
horizon: 3
controller:
  method: mwcc-dp
  mission: {length: 6, risk: 0.2}
  grid: {states: [401], inputs: 21, margin: 0.5}
