# A coupled 2 x 2 closed loop (reference and correction enter the same
# inputs) with the PD-type law u_{j+1}[k] = u_j[k] + Kp e_j[k+1]
# + Kd (e_j[k+1] - e_j[k]); Kp = 0.5 (C B)^-1 decouples the first Markov
# parameter, so I - Kp C B = I / 2.
# Run: ilc lti coupled_pd.yaml --out out_pd
name: coupled_pd
plant:
  A: [[0.9, 0.1, 0], [-0.1, 0.8, 0.05], [0, 0, 0.7]]
  B: [[1, 0], [0.2, 0.5], [0, 1]]
  C: [[1, 0, 0.5], [0, 1, -0.3]]
  Ts: 0.01
reference: servo_reference.csv
reference_inputs: [0, 1]
correction_inputs: [0, 1]   # the same indices: corrections add to the references
trials: 12
law:
  type: pd
  kp: [[1, -2.5], [-1, 5]]
  kd: 0
  preview: 1
