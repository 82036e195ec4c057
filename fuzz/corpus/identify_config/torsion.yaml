# The torsional link mode of Joints 3 and 4 (TorsionalLinkMode,
# drive_models.h) at the top, Joint 6 extended, from a Joint 2 excitation
# log of the closed-loop simulator (docs/identify.md). Make the log, then
# identify (from the repository root):
#
#   ilc simulate --out out/joint2 --excite 2 --height 6.1 --extension 1.8 \
#     --amplitude 3e-4 --f-min 1.5 --f-max 8 --duration 8
#   ilc identify examples/identify/torsion.yaml --out out/torsion_identify
#
# The twist is driven by the motion of every joint through the mass matrix
# (the column axes are offset from Joint 2's, and the twist swings the
# carriage and the arms): the input is the base motion
# u = sum_j beta_j q_lj and the output w = psi - q_l2 + u, psi the hand yaw
# from the laser tracker's two points, (base_x - tip_x) / 2.2 m (small
# angles); see CoupledTorsionData in torsion_model.h. The couplings beta_j
# at this posture are summary.json's torsion_mode.joint_coupling of the
# simulate run (q_l3, q_l4, the lifts, do not couple):
#   q_l1 -0.260343 rad/m, q_l2 0.996513, q_l5 -0.0602619, q_l6 0.10345.
# The output's q_l2 term is then (beta_2 - 1) q_l2 = -0.003487 q_l2.
# With q_l2 alone as input and psi as output (beta_2 = 1, the others 0)
# k_t comes out 1.5 % low.
#
# Base excitation determines k_t / I and d_t / I only: I is held at the
# mass model's lumped inertia (torsion_mode.inertia_kgm2, 783.58 kg m^2
# here); the plant's k_t is 4.70e5 N m/rad (docs/robot.md, Torsion of the vertical links).
logs:
  estimation: ../../out/joint2/log.csv
columns:
  input:
    {name: q_l2, scale: 0.996513, unit: rad,
     plus: [{name: q_l1, scale: -0.260343}, {name: q_l5, scale: -0.0602619},
            {name: q_l6, scale: 0.10345}]}
  outputs:
    - {name: base_x, scale: 0.45454545454545453, unit: rad,
       plus: [{name: tip_x, scale: -0.45454545454545453},
              {name: q_l2, scale: -0.003487}, {name: q_l1, scale: -0.260343},
              {name: q_l5, scale: -0.0602619}, {name: q_l6, scale: 0.10345}]}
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
