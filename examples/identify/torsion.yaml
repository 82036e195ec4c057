# The torsional link mode of Joints 3 and 4 (TorsionalLinkMode,
# drive_models.h) at the top, Joint 6 extended, from a Joint 2 excitation
# log of the closed-loop simulator (docs/identify.md). The input is the
# Joint 2 rotation q_l2, the output the hand yaw from the laser tracker's
# two points, psi = (base_x - tip_x) / 2.2 m (small angles). Make the log,
# then identify (from the repository root):
#
#   ilc simulate --out out/joint2 --excite 2 --height 6.1 --extension 1.8 \
#     --amplitude 3e-4 --f-min 1.5 --f-max 8 --duration 8
#   ilc identify examples/identify/torsion.yaml --out out/torsion_identify
#
# Base excitation determines k_t / I and d_t / I only: I is held at the
# mass model's lumped inertia (LumpedTorsionMode, torsion_model.h: 784 kg
# m^2 here); the plant's k_t is 4.70e5 N m/rad (spec. section 3).
logs:
  estimation: ../../out/joint2/log.csv
columns:
  input: {name: q_l2, unit: rad}
  outputs:
    - {name: base_x, scale: 0.45454545454545453, unit: rad,
       plus: [{name: tip_x, scale: -0.45454545454545453}]}
model:
  kind: torsion
parameters:
  I: {value: 783.58, fixed: true}        # kg m^2
  k_t: 4.0e5                             # N m/rad
  d_t: 1600                              # N m s/rad
  psi_0: {value: 0.0, fixed: false, scale: 1.0e-5}
estimator:
  method: output_error
  shooting_interval: 200
  input_hold: linear
  output_noise_std: [1.3e-5]             # rad: sqrt(2) x 20 um / 2.2 m
  max_iterations: 20
