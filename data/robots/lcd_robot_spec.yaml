# LCD substrate transfer robot: plant, nominal model, controller and sensors.
#
# Read by ilc::robot::LoadRobotParameters / LoadRobotConfig
# (lib/include/ilc/robot/parameters_io.h). Every key is required
# unless marked optional; unknown keys are errors. Units are SI and are
# written in the key (m, kg, kgm2 = kg m^2, nm = N m, nms = N m s, hz).
# "Load units" of a drive: the prismatic Joints 1, 3, 4 move in m, so their
# n2 is in rad/m and kr2, dr2, dl, flc are in N/m, N s/m, N s/m and N; the
# rotary Joints 2, 5, 6 use rad, N m/rad, N m s/rad and N m.
# Described in docs/robot.md; paper: Tsai et al., sec. II, IV.

geometry:                       # top view, docs/robot.md, Geometry
  c3_m: [0.20, 0.0]             # Joint 3 axis from the Joint 2 axis, Link 2 frame
  c4_m: [0.10, 0.0]             # Joint 4 axis from the Joint 3 axis, Link 3 frame
  shoulder5_m: [0.65, 0.0]      # Joint 5 (upper hand) shoulder on Link 4
  shoulder6_m: [-0.65, 0.0]     # Joint 6 (lower hand) shoulder on Link 4
  arm_link_length_m: 1.0        # upper arm = forearm = a; wrist at 2 a cos(b) along Link 4's +Y
  hand_com_offset_m: 1.2        # hand centre of mass at wrist + (0, 1.2)
  tracker_base_offset_m: 0.1    # laser-tracker base point at wrist + (0, 0.1)
  tracker_tip_offset_m: 2.3     # laser-tracker tip point at wrist + (0, 2.3)
  base_height_m: 1.6            # hand height z_h = 1.6 + z3 + z4
  upper_hand_height_m: 0.25     # Joint 5 hand above z_h (informative; planar model)
  lift_max_m: 2.25              # z3, z4 in [0, 2.25] m, so z_h in [1.6, 6.1] m

inertia:                        # docs/robot.md, Masses and inertias (representative values)
  gravity_mps2: 9.81
  carriage_mass_kg: 1500        # Link 1, translates only
  link2: {mass_kg: 700, izz_kgm2: 60}      # lower column, CoM on the Joint 2 axis
  link3: {mass_kg: 400, izz_kgm2: 30}      # middle column, CoM on the Joint 3 axis
  link4: {mass_kg: 300, izz_kgm2: 25}      # top carriage with both arm drives, CoM on the Joint 4 axis
  upper_arm: {mass_kg: 40, izz_kgm2: 4}    # each arm, CoM mid-link
  forearm: {mass_kg: 30, izz_kgm2: 3}      # each arm, CoM mid-link
  hand: {mass_kg: 35, izz_kgm2: 18}        # each fork, CoM at wrist + hand_com_offset
  payload:                                 # 7.5G glass, 1.95 x 2.25 x 0.002 m
    mass_kg: 22
    izz_kgm2: 16.2
    com_offset_m: 1.2                      # CoM at wrist + (0, 1.2)
    hand: 6                                # hand that carries it: 5, 6 (0: never)

torsion:                        # docs/robot.md, Torsion of the vertical links: k_t(z) = k l0 / (l0 + z)
  # CALIBRATED (docs/robot.md, Calibration) with the task's move time (move_s = 1.6 s,
  # TaskOptions): the starting values 2.8e6 / 1.9e6 with
  # 1.4 s moves gave a tip X error of [-11.7, +4.2] mm, RMS 3.7 mm at 6.1 m
  # (the Joint 2 servo yields to the twisting torque too, which the 1-DOF
  # estimate of docs/robot.md, Calibration, leaves out), with the first torsional mode at
  # 3.1 Hz. Both stiffnesses x1.35 and 1.6 s moves give [-6.3, +1.9] mm,
  # RMS 2.19 mm, spectral peak 0.56 Hz (97 % of the energy below 2 Hz),
  # torsional mode 3.49 Hz with Joint 6 extended, phi_e / (ph3 + ph4)
  # correlation 0.994; at 1.6 m RMS 0.94 mm (tests/robot/task_test.cpp).
  k3_nm_per_rad: 3.78e6         # Link 2 twist (Joint 3); 1.16e6 at the top (z3 = 2.25 m)
  k4_nm_per_rad: 2.565e6        # Link 3 twist (Joint 4); 7.9e5 at the top
  l0_m: 1.0
  # About 5 % damping of the first torsional mode at the top
  # (d = 2 zeta sqrt(k_t I) with I ~ 850 kg m^2 for the start values).
  d3_nms_per_rad: 2700
  d4_nms_per_rad: 2200

friction:
  # Coulomb friction f sgn(v) is smoothed as f v / sqrt(v^2 + v_s^2); v_s is this
  # value on the motor side and this divided by the gear ratios on the
  # load side. 0.5 rad/s of a motor is 1/40 .. 1/1000 of
  # its speed during the task, so the friction is at full value while moving.
  coulomb_velocity_scale_rad_per_s: 0.5

# Two-stage elastic drives (paper eqs. 1-3), derived by
# derive_drive_parameters.py: k_r1 N2^2 = k_r2 = 2 k_req with k_req giving
# the locked-motor mode of docs/robot.md, Elastic drives, at the middle of the task (8, 10,
# 15, 15, 25, 25 Hz), dampers for 4 % damping split the same way, Coulomb
# friction 2 % and viscous 1 % of a rated motor torque (12, 12, 15, 10, 15,
# 15 N m) on the motor and load sides, a little viscous loss on the
# intermediate (the plant treats its inertia as negligible; see plant.h).
drives:
  joint1:                       # carriage along X (prismatic)
    n1: 10
    n2: 25                      # rad/m
    jm_kgm2: 4.0e-3
    ji_kgm2: 1.0e-3
    kr1_nm_per_rad: 2.532e4
    dr1_nms_per_rad: 40.3
    kr2: 1.583e7                # N/m
    dr2: 2.519e4                # N s/m
    dm_nms_per_rad: 4.8e-4
    di_nms_per_rad: 0.024
    dl: 30                      # N s/m
    fmc_nm: 0.24
    flc: 60                     # N
  joint2:                       # Link 2 yaw (rotary)
    n1: 5
    n2: 30
    jm_kgm2: 4.0e-3
    ji_kgm2: 1.0e-3
    kr1_nm_per_rad: 4392
    dr1_nms_per_rad: 5.592
    kr2: 3.953e6                # N m/rad
    dr2: 5033                   # N m s/rad
    dm_nms_per_rad: 8.0e-4
    di_nms_per_rad: 0.01
    dl: 18                      # N m s/rad
    fmc_nm: 0.24
    flc: 36                     # N m
  joint3:                       # lift of Link 3 (prismatic)
    n1: 3
    n2: 314.16                  # rad/m
    jm_kgm2: 2.0e-3
    ji_kgm2: 5.0e-4
    kr1_nm_per_rad: 167.8
    dr1_nms_per_rad: 0.1424
    kr2: 1.656e7
    dr2: 1.405e4
    dm_nms_per_rad: 5.0e-4
    di_nms_per_rad: 2.25e-3
    dl: 444.1
    fmc_nm: 0.3
    flc: 282.7
  joint4:                       # lift of Link 4 (prismatic)
    n1: 3
    n2: 314.16
    jm_kgm2: 2.0e-3
    ji_kgm2: 5.0e-4
    kr1_nm_per_rad: 95.76
    dr1_nms_per_rad: 0.08128
    kr2: 9.451e6
    dr2: 8022
    dm_nms_per_rad: 3.33e-4
    di_nms_per_rad: 1.5e-3
    dl: 296.1
    fmc_nm: 0.2
    flc: 188.5
  joint5:                       # upper hand's arm (rotary)
    n1: 4
    n2: 20
    jm_kgm2: 1.5e-3
    ji_kgm2: 3.0e-4
    kr1_nm_per_rad: 2.153e4
    dr1_nms_per_rad: 10.96
    kr2: 8.611e6
    dr2: 4386
    dm_nms_per_rad: 6.0e-4
    di_nms_per_rad: 4.8e-3
    dl: 3.84
    fmc_nm: 0.3
    flc: 24
  joint6:                       # lower hand's arm (rotary)
    n1: 4
    n2: 20
    jm_kgm2: 1.5e-3
    ji_kgm2: 3.0e-4
    kr1_nm_per_rad: 3.713e4
    dr1_nms_per_rad: 18.91
    kr2: 1.485e7
    dr2: 7564
    dm_nms_per_rad: 6.0e-4
    di_nms_per_rad: 4.8e-3
    dl: 3.84
    fmc_nm: 0.3
    flc: 24
