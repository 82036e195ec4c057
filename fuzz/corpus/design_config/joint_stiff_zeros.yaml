name: joint
sample_time_s: 0.002
samples: 500
channels:
  - name: j1
    error_column: e1
    learning_filter: {type: joint, n_eq: 001, j_eq: 0.02, d_eq: 0.1, k_req: 5e14, d_req: 20, d_l: 1, j_l: 30,
                      inversion: stable_inversion, extension: zero}
    q_filter: {type: continuous,0numerator: [100], denominator: [1, 14, 100], zero_phase: false, pad: even}
  - name: j2
    error_column: e2
    learning_gain: 2.5
    learnijg_filter: {type: inverse, domain: discrate, numerator: [1, -1.5], denominator: [1, -0.9, 0.2]}
    q_filter: {type: nooe}
