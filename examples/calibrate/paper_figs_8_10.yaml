# The simulated robot calibrated to the paper's serial ILC result
# (Tsai et al., figs. 8-9 at 6.1 m; docs/calibration.md):
#   ilc calibrate-robot --config examples/calibrate/paper_figs_8_10.yaml \
#       --params data/robots/lcd_robot_spec.yaml --out out/calibration
# Each value is a plant property the paper does not give, with the range a
# robot of this kind plausibly has.
fit:
  torsion_damping_ratio: [0.02, 0.10]      # twist modes at the top: 2-10 %
  coulomb_friction_percent: [0.5, 4.0]     # every drive, % of its rated motor torque
  torsion_stiffness_scale: [0.85, 1.15]    # k3, k4 around the fig. 4 calibration
sensitivity:
  points: 5
  values:                                  # not plant values: varied, never fitted
    move_s: [1.2, 1.6]                     # the spec's extension time
    nominal_model_error_percent: [0, 10]   # the controller's model: inertias -e, stiffnesses +e
targets:                                   # the paper's figs. 8-9 and fig. 4
  rms_after_iteration_1_mm: 0.35
  rms_last_mm: 0.22
  peak_to_peak_reduction_percent: 83
  rms_rise_percent: 5
  first_rms_mm: [1.5, 2.5]
  first_min_mm: [-8, -6]
  first_max_mm: [1, 3]
study: {iterations: 20, height_m: 6.1}
optimizer: {max_evaluations: 40, relative_tolerance: 1e-3}
