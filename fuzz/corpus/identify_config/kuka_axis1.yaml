# Axis 1 of a KUKA KR300 R2500 ultra SE from real logs (Weigand et al.,
# IROS 2021; docs/identify.md, "Worked example: axis 1 of a KUKA KR300").
# The logs are not part of this repository: they are read from
# ../shared/data/kuka-kr300 beside the repository's top folder. From the
# repository's top folder:
#
#   ilc identify examples/identify/kuka_axis1.yaml --out out/kuka_axis1
#
# Motor and link-side encoders (degrees, the motor side already divided by
# the gear ratio) and the motor torque, 4 ms, logged in the robot's closed
# loop. The motor equation alone is fitted (the link encoder an input):
# its gear is a stiffness curve with a backlash band and a Dahl
# hysteresis. Change model.gear to {stiffness: linear} (or cubic, or
# hysteresis: none) to compare the gears by the validation fit of log B.
logs:
  estimation: ../../../shared/data/kuka-kr300/rec_FF_A_08ms.csv   # relative to this file
  validation: ../../../shared/data/kuka-kr300/rec_FF_B_08ms.csv
columns:
  input: {name: tau_abs_Nm_1, unit: N m}
  outputs:
    - {name: q_mot_deg_1, scale: 0.017453292519943295, unit: rad}
    - {name: q_se_deg_1, scale: 0.017453292519943295, unit: rad}
model:
  kind: two_mass_gear
  friction_velocity_scale: 0.005        # rad/s, link side
  motor_output_on_load_side: true
  gear: {stiffness: backlash, hysteresis: dahl}
parameters:
  N: {value: 256.86, fixed: true}       # the authors' gear ratio
  J_m: {value: 0.00923, fixed: true}    # kg m^2, the authors' motor inertia
  d_m: 0.01                             # N m s/rad; with this gear d_m and f_mc end on
  f_mc: 1.0                             # N m; their bound 0 (docs/identify.md)
  tau_m: {value: 0.0, fixed: true}      # it and e_l both shift the deflection
  k_r: 1.3e6                            # N m/rad, outside the backlash band
  d_r: 1.0e3                            # N m s/rad
  e_l: {value: 0.0, fixed: false, scale: 1.0e-3}   # rad, link encoder offset
  b: {value: 2.0e-4, scale: 1.0e-4}     # rad, half-width of the band
  k_b: 3.0e5                            # N m/rad, inside the band
  k_h: 2.0e6                            # N m/rad, Dahl stiffness
  f_h: 1000                             # N m, Dahl saturation torque
estimator:
  method: output_error
  motor_equation_only: true
  shooting_interval: 50
  substeps: 2
  segments: 4
