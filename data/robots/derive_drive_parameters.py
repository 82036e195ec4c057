#!/usr/bin/env python3
"""Derives the drive parameters of data/robots/lcd_robot.yaml.

For each joint the equivalent transmission stiffness k_req is set so that
the locked-motor load-side mode sqrt(k_req / J_l) hits the
target of docs/robot.md, Elastic drives, with J_l the diagonal load inertia of the
multibody model at the middle of the Joint 6 task at the top (z3 = z4 =
2.25 m, Joint 6 extension e = 0.4 m, Joint 5 retracted; printed by the
robot tests). The compliance is split equally between the two stages,
k_r1 N2^2 = k_r2 = 2 k_req, which makes the intermediate stage's own mode as
low as it can be for that k_req (it sets the integration step). Damping
d_req = 2 zeta sqrt(k_req J_l) with zeta = 0.04, split the same way.
Friction: Coulomb 2 % and viscous 1 % (at rated speed) of a rated motor
torque estimated from the task, on both sides.
"""
import math

joints = [
    # name, N1, N2, Jm, Ji, target Hz, J_l (load units), rated motor N m, rated motor rad/s
    ("joint1", 10, 25.0, 4e-3, 1e-3, 8.0, 3132.0, 12.0, 250.0),
    ("joint2", 5, 30.0, 4e-3, 1e-3, 10.0, 500.65, 12.0, 150.0),
    ("joint3", 3, 314.16, 2e-3, 5e-4, 15.0, 932.0, 15.0, 300.0),
    ("joint4", 3, 314.16, 2e-3, 5e-4, 15.0, 532.0, 10.0, 300.0),
    ("joint5", 4, 20.0, 1.5e-3, 3e-4, 25.0, 174.5, 15.0, 250.0),
    ("joint6", 4, 20.0, 1.5e-3, 3e-4, 25.0, 300.98, 15.0, 250.0),
]
zeta = 0.04
for name, n1, n2, jm, ji, f, jl, tau_rated, w_rated in joints:
    w = 2 * math.pi * f
    k_req = w * w * jl
    d_req = 2 * zeta * math.sqrt(k_req * jl)
    kr2 = 2 * k_req
    kr1 = 2 * k_req / n2**2
    dr2 = 2 * d_req
    dr1 = 2 * d_req / n2**2
    neq = n1 * n2
    fmc = 0.02 * tau_rated
    flc = 0.02 * tau_rated * neq
    dm = 0.01 * tau_rated / w_rated
    di = 0.005 * tau_rated * n1 / (w_rated / n1)
    dl = 0.01 * tau_rated * neq / (w_rated / neq)
    print(f"{name}: kr1 {kr1:.4g} kr2 {kr2:.4g} dr1 {dr1:.4g} dr2 {dr2:.4g} "
          f"fmc {fmc:.3g} flc {flc:.4g} dm {dm:.3g} di {di:.3g} dl {dl:.4g}")
