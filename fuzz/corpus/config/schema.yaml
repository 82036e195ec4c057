name: fuzz
trials: 5
gain: 0.5
enabled: false
plant:
  A: [[1, 0.1], [0, 1]]
  B: [0, 1]
  Ts: 0.01
inputs: [0, 1]
laws:
  - {type: pd, weights: [1, 2]}
  - type: gradient
