plant: {A: [[0.5]], B: [[1]], C: [[1]], D: [[0.1]], Ts: 0.1}
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 1
law: {type: gradient, step: 0.5}
