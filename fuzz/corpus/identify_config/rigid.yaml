logs:
  estimation: rigid_drive.csv
  validation: [a.csv, b.mat]
columns:
  time: t
  input: u
  outputs: [{name: q, unit: rad}]
model: {kind: rigid, friction_velocity_scale: 0.01}
parameters:
  J: {value: 0.08, lower: 0.0}
  d: 0.1
  f_c: 0.2
  tau_0: {value: 0.0, scale: 1.0}
estimator: {method: output_error, shooting_interval: 100}
