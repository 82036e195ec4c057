#!/usr/bin/python3
"""Reference data for the drive identification tests.

Simulates, with scipy's adaptive integrator at tight tolerances (independent
of the toolkit's fixed-step RK4), two drives under a sampled PD position
loop (closed loop, 1 kHz, zero-order-hold torque), and writes the applied
torque and the positions, noise-free:

  rigid_drive.csv     t, u, q                         (rigid drive with friction)
  two_mass_drive.csv  t, u, theta_m, theta_l          (two-mass drive, eqs. 5-6)
  two_stage_drive.csv t, u, theta_m, theta_l          (two-stage drive, eqs. 1-3,
                      Joint 2 of data/robots/lcd_robot_spec.yaml with a 500 kg m^2 load)

Models (S(v) = tanh(v / v_s), v_s = 0.01 rad/s on the load side, v_s N on
the motor side):
  rigid:    J q'' = u - d q' - f_c S(q') - tau_0
  two-mass: J_m th_m'' = u - d_m th_m' - f_mc S(th_m'/N) - tau_m - tau_s / N
            J_l th_l'' = tau_s - d_l th_l' - f_lc S(th_l') - tau_l
            tau_s = k_r (th_m/N - th_l) + d_r (th_m'/N - th_l')
  two-stage: eqs. (1)-(3) with S() on each side (v_s N1 N2 on the motor,
            v_s N2 on the intermediate)
The true parameters are printed and repeated in the tests.

Run: python3 make_drive_data.py   (writes next to this script)
"""
import os

import numpy as np
from scipy.integrate import solve_ivp

TS = 1e-3
VS = 0.01
HERE = os.path.dirname(os.path.abspath(__file__))


def reference(t, amps, freqs, phases):
    r = np.zeros_like(t)
    rd = np.zeros_like(t)
    for a, f, p in zip(amps, freqs, phases):
        w = 2 * np.pi * f
        r += a * np.sin(w * t + p)
        rd += a * w * np.cos(w * t + p)
    return r, rd


def closed_loop(rhs, x0, n, control):
    """Sampled control: u[k] from x(t_k), held over [t_k, t_k+1)."""
    x = np.array(x0, dtype=float)
    xs = np.zeros((n, len(x)))
    us = np.zeros(n)
    for k in range(n):
        xs[k] = x
        u = control(k, x)
        us[k] = u
        if k + 1 < n:
            sol = solve_ivp(lambda t, y: rhs(y, u), (0.0, TS), x, method="DOP853",
                            rtol=1e-11, atol=1e-13)
            x = sol.y[:, -1]
    return us, xs


def rigid():
    J, d, fc, tau0 = 0.05, 0.2, 0.5, 0.3
    n = 4000
    t = np.arange(n) * TS
    r, rd = reference(t, [0.8, 0.3, 0.1], [0.7, 2.3, 5.1], [0.0, 1.0, 2.0])
    kp, kd = 40.0, 2.0

    def rhs(x, u):
        return [x[1], (u - d * x[1] - fc * np.tanh(x[1] / VS) - tau0) / J]

    def control(k, x):
        return kp * (r[k] - x[0]) + kd * (rd[k] - x[1])

    u, x = closed_loop(rhs, [0.0, 0.0], n, control)
    np.savetxt(os.path.join(HERE, "rigid_drive.csv"), np.column_stack([t, u, x[:, 0]]),
               delimiter=",", header="t,u,q", comments="", fmt="%.17g")
    print("rigid: J d f_c tau_0 =", J, d, fc, tau0)


def two_mass():
    Jm, dm, fmc, taum = 4e-3, 1e-3, 0.02, 0.0
    Jl, dl, flc, taul = 2.0, 0.5, 1.0, 0.5
    kr, dr, N = 5000.0, 10.0, 10.0
    n = 5000
    t = np.arange(n) * TS
    r, rd = reference(t, [0.5, 0.15, 0.03, 0.01], [0.5, 1.7, 4.3, 9.0], [0.0, 0.5, 1.5, 2.5])
    kp, kd = 2.0, 0.05  # motor-side PD, motor rad

    def rhs(x, u):
        tau_s = kr * (x[0] / N - x[2]) + dr * (x[1] / N - x[3])
        return [x[1],
                (u - dm * x[1] - fmc * np.tanh(x[1] / (N * VS)) - taum - tau_s / N) / Jm,
                x[3],
                (tau_s - dl * x[3] - flc * np.tanh(x[3] / VS) - taul) / Jl]

    def control(k, x):
        return kp * (N * r[k] - x[0]) + kd * (N * rd[k] - x[1])

    u, x = closed_loop(rhs, [0.0, 0.0, 0.0, 0.0], n, control)
    np.savetxt(os.path.join(HERE, "two_mass_drive.csv"),
               np.column_stack([t, u, x[:, 0], x[:, 2]]), delimiter=",",
               header="t,u,theta_m,theta_l", comments="", fmt="%.17g")
    print("two-mass: J_m d_m f_mc tau_m J_l d_l f_lc tau_l k_r d_r N =",
          Jm, dm, fmc, taum, Jl, dl, flc, taul, kr, dr, N)


def two_stage():
    # Joint 2 of data/robots/lcd_robot_spec.yaml; load inertia for the 10 Hz
    # locked-motor mode of the equivalent drive.
    Jm, dm, fmc = 4.0e-3, 8.0e-4, 0.24
    N1, kr1, dr1 = 5.0, 4392.0, 5.592
    Ji, di, fic = 1.0e-3, 0.01, 0.6
    N2, kr2, dr2 = 30.0, 3.953e6, 5033.0
    Jl, dl, flc = 500.0, 18.0, 36.0
    N = N1 * N2
    n = 5000
    t = np.arange(n) * TS
    r, rd = reference(t, [0.05, 0.02, 0.004, 0.001], [0.5, 1.7, 4.3, 9.5], [0.0, 0.5, 1.5, 2.5])
    kp, kd = 1.0, 0.02  # motor-side PD, motor rad

    def rhs(x, u):
        tau1 = kr1 * (x[0] / N1 - x[2]) + dr1 * (x[1] / N1 - x[3])
        tau2 = kr2 * (x[2] / N2 - x[4]) + dr2 * (x[3] / N2 - x[5])
        return [x[1],
                (u - dm * x[1] - fmc * np.tanh(x[1] / (N * VS)) - tau1 / N1) / Jm,
                x[3],
                (tau1 - tau2 / N2 - di * x[3] - fic * np.tanh(x[3] / (N2 * VS))) / Ji,
                x[5],
                (tau2 - dl * x[5] - flc * np.tanh(x[5] / VS)) / Jl]

    def control(k, x):
        return kp * (N * r[k] - x[0]) + kd * (N * rd[k] - x[1])

    u, x = closed_loop(rhs, [0.0] * 6, n, control)
    np.savetxt(os.path.join(HERE, "two_stage_drive.csv"),
               np.column_stack([t, u, x[:, 0], x[:, 4]]), delimiter=",",
               header="t,u,theta_m,theta_l", comments="", fmt="%.17g")
    k_req = 1.0 / (1.0 / (kr1 * N2**2) + 1.0 / kr2)
    d_req = 1.0 / (1.0 / (dr1 * N2**2) + 1.0 / dr2)
    print("two-stage: k_req d_req J_eq =", k_req, d_req, Jm + Ji / N1**2)


if __name__ == "__main__":
    rigid()
    two_mass()
    two_stage()
