# A mass-spring-damper m x'' + c x' + k x = F whose force is learned by a
# Q-filtered plant inverse (ZPETC). The design model has m = 1 kg,
# c = 4 N s/m, k = 100 N/m; the "true" plant is 20 % heavier.
# Run: ilc lti msd_plant_inverse.yaml --out out_msd
name: msd_plant_inverse
plant:                      # m = 1.2 kg: A = [[0, 1], [-k/m, -c/m]], B = [[0], [1/m]]
  A: [[0, 1], [-83.33333333333333, -3.3333333333333335]]
  B: [[0], [0.8333333333333334]]
  C: [[1, 0]]               # y = x in m
  Ts: 0.001                 # s
  continuous: true          # discretized by zero-order hold at Ts
model:                      # the design model: m = 1 kg
  A: [[0, 1], [-100, -4]]
  B: [[0], [1]]
  C: [[1, 0]]
  Ts: 0.001
  continuous: true
reference: msd_reference.csv  # t[s], x[m]: a 0.1 m move
reference_inputs: []        # the reference drives no input (open loop)
correction_inputs: [0]      # the learned force F
trials: 15
law:
  type: plant-inverse
  learning_gain: 1.0
  inversion: zpetc
  cancellable_zero_radius: 0.9  # keep the sampling zero near z = -1 out of the inverse
  q_filter: {type: butterworth, order: 4, cutoff_hz: 10, zero_phase: true}
