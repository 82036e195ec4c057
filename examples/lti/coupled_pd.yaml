# A coupled 2 x 2 plant x[k+1] = A x[k] + B w[k], y = x, whose inputs carry
# the references and the corrections (the same indices: the corrections
# add to the references), with the PD-type law
#   u_{j+1}[k] = u_j[k] + Kp e_j[k+1] + Kd (e_j[k+1] - e_j[k]).
# Its learning filter is L(z) = (Kp + Kd) z - Kd; with
#   Kp + Kd = g B^-1 and Kd = g A B^-1, g = 0.5,
# L = g P^-1, so every trial halves the error (I - L P = I / 2).
# Run: ilc lti coupled_pd.yaml --out out_pd
name: coupled_pd
plant:
  A: [[0.9, 0.05], [0, 0.8]]
  B: [[0.5, 0], [0.1, 0.4]]
  C: [[1, 0], [0, 1]]
  Ts: 0.01
reference: servo_reference.csv
reference_inputs: [0, 1]
correction_inputs: [0, 1]
trials: 12
law:
  type: pd
  kp: [[0.1125, -0.0625], [-0.05, 0.25]]
  kd: [[0.8875, 0.0625], [-0.2, 1.0]]
  preview: 1
