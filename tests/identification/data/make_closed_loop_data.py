#!/usr/bin/python3
"""Reference data for the closed-loop output-error tests (DIDIM).

Simulates, with scipy's adaptive integrator at tight tolerances
(independent of the toolkit's fixed-step RK4), two plants in the loop of a
sampled PID position controller (1 kHz, zero-order-hold torque) and writes
the controller's reference, the torque it applied and the positions,
noise-free:

  closed_loop_rigid.csv     t, r, u, q                (rigid axis, PID)
  closed_loop_two_mass.csv  t, r, u, theta_m, theta_l (two-mass drive, PI on
                            the motor position seen on the load side + D)

Controller (as ClosedLoop in drive_models.h), at every sample t_k:
  e_k = r_k - q(t_k),  u_k = kp e_k + ki I(t_k) + kd (r'_k - q'(t_k)),
  I' = r_k - q(t) between samples (integrated with the plant), I(0) = 0,
  r'_k = (r_{k+1} - r_{k-1}) / (2 Ts) (one-sided at the ends),
with q the controlled position: the rigid axis's, or th_m / N for the
two-mass drive.
Plants (S(v) = tanh(v / v_s), v_s = 0.01 rad/s on the load side):
  rigid:    J q'' = u - d q' - f_c S(q') - tau_0
  two-mass: J_m th_m'' = u - d_m th_m' - f_mc S(th_m'/N) - tau_m - tau_s / N
            J_l th_l'' = tau_s - d_l th_l' - f_lc S(th_l') - tau_l
            tau_s = k_r (th_m/N - th_l) + d_r (th_m'/N - th_l')
The true parameters and gains are printed and repeated in the tests.

Run: python3 make_closed_loop_data.py   (writes next to this script)
"""
import os

import numpy as np
from scipy.integrate import solve_ivp

TS = 1e-3
VS = 0.01
HERE = os.path.dirname(os.path.abspath(__file__))


def reference(t, amps, freqs, phases):
    r = np.zeros_like(t)
    for a, f, p in zip(amps, freqs, phases):
        r += a * np.sin(2 * np.pi * f * t + p)
    return r


def rate(r):
    d = np.empty_like(r)
    d[1:-1] = (r[2:] - r[:-2]) / (2 * TS)
    d[0] = (r[1] - r[0]) / TS
    d[-1] = (r[-1] - r[-2]) / TS
    return d


def closed_loop(plant, n_plant, controlled, r, gains):
    """plant(x, u) -> dx; controlled(x) -> (q, q')."""
    kp, ki, kd = gains
    rd = rate(r)
    n = len(r)
    x = np.zeros(n_plant + 1)  # plant states, then I
    xs = np.zeros((n, n_plant + 1))
    us = np.zeros(n)
    for k in range(n):
        xs[k] = x
        q, qd = controlled(x)
        u = kp * (r[k] - q) + ki * x[n_plant] + kd * (rd[k] - qd)
        us[k] = u
        if k + 1 == n:
            break

        def rhs(_t, z, u=u, rk=r[k]):
            dz = np.zeros_like(z)
            dz[:n_plant] = plant(z, u)
            dz[n_plant] = rk - controlled(z)[0]
            return dz

        sol = solve_ivp(rhs, (0.0, TS), x, method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
    return us, xs


def rigid():
    J, d, fc, tau0 = 0.05, 0.2, 0.5, 0.3
    gains = (20.0, 20.0, 1.4)
    n = 4000
    t = np.arange(n) * TS
    r = reference(t, [0.3, 0.2, 0.1, 0.05], [0.3, 0.7, 1.3, 2.1], [0.0, 1.0, 2.0, 0.5])

    def plant(x, u):
        return [x[1], (u - d * x[1] - fc * np.tanh(x[1] / VS) - tau0) / J]

    u, x = closed_loop(plant, 2, lambda x: (x[0], x[1]), r, gains)
    np.savetxt(os.path.join(HERE, "closed_loop_rigid.csv"),
               np.column_stack([t, r, u, x[:, 0]]), delimiter=",",
               header="t,r,u,q", comments="", fmt="%.17g")
    print("rigid: J d f_c tau_0 =", J, d, fc, tau0, "; kp ki kd =", gains)


def two_mass():
    Jm, dm, fmc, taum = 4e-3, 1e-3, 0.02, 0.0
    Jl, dl, flc, taul = 2.0, 0.5, 1.0, 0.5
    kr, dr, N = 5000.0, 10.0, 10.0
    gains = (24.0, 48.0, 3.4)
    n = 4000
    t = np.arange(n) * TS
    r = reference(t, [0.2, 0.1, 0.05, 0.02, 0.01], [0.3, 0.9, 2.3, 5.1, 9.7],
                  [0.0, 1.0, 2.0, 0.5, 1.5])

    def plant(x, u):
        tau_s = kr * (x[0] / N - x[2]) + dr * (x[1] / N - x[3])
        return [x[1],
                (u - dm * x[1] - fmc * np.tanh(x[1] / (N * VS)) - taum - tau_s / N) / Jm,
                x[3],
                (tau_s - dl * x[3] - flc * np.tanh(x[3] / VS) - taul) / Jl]

    u, x = closed_loop(plant, 4, lambda x: (x[0] / N, x[1] / N), r, gains)
    np.savetxt(os.path.join(HERE, "closed_loop_two_mass.csv"),
               np.column_stack([t, r, u, x[:, 0], x[:, 2]]), delimiter=",",
               header="t,r,u,theta_m,theta_l", comments="", fmt="%.17g")
    print("two-mass: J_m d_m f_mc tau_m J_l d_l f_lc tau_l k_r d_r N =",
          Jm, dm, fmc, taum, Jl, dl, flc, taul, kr, dr, N, "; kp ki kd =", gains)


if __name__ == "__main__":
    rigid()
    two_mass()
