# Joint 1 (the carriage along X) of the LCD substrate transfer robot as the
# equivalent two-mass drive of eqs. (5)-(6), from an excitation log of the
# closed-loop simulator (docs/identify.md, "Worked example: the simulated
# robot"). Make the log, then identify (from the repository root):
#
#   ilc simulate --out out/joint1 --excite 1 --height 1.6 --extension -1.0 \
#     --amplitude 1e-3 --f-min 3 --f-max 20 --duration 6
#   ilc identify examples/identify/joint1_two_mass.yaml --out out/joint1_identify
#
# Bottom posture with both hands retracted, so that the carriage's load is
# nearly free of the yaw coupling; chirp 3-20 Hz around the 8 Hz
# locked-motor mode. Starting values are 10 % off eq. (4) of the plant file
# (data/robots/lcd_robot.yaml).
logs:
  estimation: ../../out/joint1/log.csv   # relative to this file
columns:
  input: {name: tau_1, unit: N m}        # motor torque
  outputs:
    - {name: q_m1, unit: rad}            # motor encoder
    - {name: q_l1, unit: m}              # carriage position
model:
  kind: two_mass
  load_motion: linear
  friction_velocity_scale: 0.002         # m/s: the plant's 0.5 rad/s of the motor / N_eq
parameters:
  N: {value: 250, fixed: true}           # rad/m: N1 N2 = 10 x 25
  J_m: 0.0044                            # kg m^2
  d_m: {value: 0.0, fixed: true}         # N m s/rad: this log does not determine it (the fit puts it on its bound 0)
  f_mc: 0.26                             # N m
  tau_m: {value: 0.0, fixed: true}
  J_l: 2850                              # kg
  d_l: 33                                # N s/m
  f_lc: 55                               # N
  tau_l: {value: 0.0, fixed: true}       # no gravity along X
  k_r: 7.2e6                             # N/m
  d_r: 13850                             # N s/m
estimator:
  method: output_error
  shooting_interval: 100
  max_iterations: 20
robot_export: {joint: joint1}            # DIR/robot_drive.yaml: equivalent_drives.joint1
