plant:
  A: [[0.9, 0.1], [0, 0.7]]
  B: [[0], [1]]
  C: [[1, 0]]
  Ts: 0.1
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 3
law:
  type: plant-inverse
  learning_gain: 0.8
  inversion: zpetc
  cancellable_zero_radius: 0.9
  extension: hold
  q_filter: {type: butterworth, order: 2, cutoff_hz: 1, zero_phase: true, pad: odd}
  order: current
