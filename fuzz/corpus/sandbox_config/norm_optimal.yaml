name: nmp
plant:
  A: [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]]
  B: [[1], [0], [0]]
  C: [[0.5, -0.9, 0.225]]
  D: [[0]]
  Ts: 0.1
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 20
law:
  type: norm-optimal
  Q: 1
  R: 0
  S: 0.001
  backend: riccati
