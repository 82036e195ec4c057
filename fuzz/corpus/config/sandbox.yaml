# A non-minimum-phase discrete plant
#   P(z) = 0.5 (z - 1.5)(z - 0.3) / ((z - 0.8)(z^2 - z + 0.34))
# (controllable canonical form) with norm-optimal ILC: no plant inverse
# exists, norm-optimal ILC converges monotonically all the same.
# Run: ilc lti nmp_norm_optimal.yaml --out out_nmp
name: nmp_norm_optimal
plant:
  A: [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]]
  B: [[1], [0], [0]]
  C: [[0.5, -0.9, 0.225]]
  D: [[0]]
  Ts: 0.01
reference: nmp_reference.csv
reference_inputs: []
correction_inputs: [0]
trials: 20
law:
  type: norm-optimal
  Q: 1                      # a number is a multiple of the identity
  R: 0
  S: 0.001
  backend: riccati
