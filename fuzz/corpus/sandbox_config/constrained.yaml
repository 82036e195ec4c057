plant: {A: [[0.5]], B: [[1]], C: [[1]], Ts: 0.1}
model: {A: [[0.6]], B: [[1]], C: [[1]], D: [[0]], Ts: 0.1}
reference: ref.csv
reference_inputs: [0]
correction_inputs: [0]
trials: 4
law: {type: constrained-norm-optimal, Q: [[1]], R: 0.01, u_min: [-1], u_max: [1], rate_max: [0.5], backend: ipm,
      solver: {ipm: {max_iterations: 50}}}
