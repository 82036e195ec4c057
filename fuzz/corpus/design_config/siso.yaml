name: siso
sample_time_s: 0.001
samples: 1500
time_column: t
sampling_tolerance: 1e-6
defaults: {learning_gain: 0.9, order: current, taper_start_s: 0.01}
channels:
  - name: x
    error_column: e_x
    error_sign: -1
    corrects: r_x
    unit: rad
    learning_filter:
      type: inverse
      domain: continuous
      numerator: [986.9604401089358]
      denominator: [1, 43.982297150257104, 986.9604401089358]
    q_filter: {type: butterworth, order: 5, cutoff_hz: 10}
