#!/usr/bin/env python3
"""Reference data for tests/core/lti_reference_test.cpp.

Writes lti_reference.json next to this script. Every number is computed by
scipy.signal / numpy (scipy 1.10, numpy 1.24), independently of the C++ code:
  discretize  - scipy.signal.cont2discrete, methods 'zoh' and 'bilinear'
  ss2tf       - scipy.signal.ss2tf
  tf2ss       - scipy.signal.tf2ss
  freqresp    - scipy.signal.freqresp / dfreqresp, one SISO channel at a time
                (these go through ss2tf polynomials and so carry errors of
                about 1e-9 relative); also C (sI - A)^-1 B + D by
                numpy.linalg.solve ("solve_re"/"solve_im"), accurate to round-off
  dlsim       - scipy.signal.dlsim (the final state x[N] by one more numpy step)
  markov      - scipy.signal.dimpulse, one input at a time
  poles_zeros - numpy.linalg.eigvals(A) for poles; numpy.roots of the ss2tf
                numerator (SISO) or eigvals(A - B D^-1 C) (square MIMO with D
                invertible) for zeros
Matrices are stored row-major as nested lists; complex values as [re, im].

Run: python3 tests/core/data/make_lti_reference.py   (needs scipy and numpy)
"""
import json
import os

import numpy as np
from scipy import signal

rng = np.random.default_rng(20240611)


def mat(M):
    return np.atleast_2d(np.asarray(M, dtype=float)).tolist()


def cplx(v):
    v = np.asarray(v, dtype=complex).ravel()
    return [[float(z.real), float(z.imag)] for z in v]


def stable_random(n, m, p, shift=3.0, with_d=True):
    A = rng.standard_normal((n, n)) - shift * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return A, B, C, D


def sysdict(A, B, C, D, Ts=0.0):
    return {"A": mat(A), "B": mat(B), "C": mat(C), "D": mat(D), "sample_time": Ts}


continuous = {
    # mass-spring-damper, position output: 1 / (s^2 + 0.4 s + 4)
    "msd": (np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [1.0]]),
            np.array([[1.0, 0.0]]), np.array([[0.0]])),
    # lead filter with feedthrough: (s + 2) / (s + 10), realized by hand
    "lead": (np.array([[-10.0]]), np.array([[1.0]]), np.array([[-8.0]]), np.array([[1.0]])),
    "mimo3x2x2": stable_random(3, 2, 2),
    "mimo4x1x3": stable_random(4, 1, 3, with_d=False),
    "mimo5x3x2": stable_random(5, 3, 2),
}

out = {"discretize": [], "ss2tf": [], "tf2ss": [], "freqresp": [], "dlsim": [], "markov": [],
       "poles_zeros": []}

for name, (A, B, C, D) in continuous.items():
    for Ts in (0.001, 0.05, 0.3):
        entry = {"name": name, "system": sysdict(A, B, C, D), "sample_time": Ts}
        for method in ("zoh", "bilinear"):
            Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), Ts, method=method)
            entry[method] = sysdict(Ad, Bd, Cd, Dd, Ts)
        out["discretize"].append(entry)

# SISO channels of several systems, continuous and discrete.
siso = {
    "msd": continuous["msd"],
    "lead": continuous["lead"],
    "rand4": stable_random(4, 1, 1),
    "rand3_strict": stable_random(3, 1, 1, with_d=False),
}
for name, (A, B, C, D) in siso.items():
    num, den = signal.ss2tf(A, B, C, D)
    out["ss2tf"].append({"name": name, "system": sysdict(A, B, C, D),
                         "numerator": num.ravel().tolist(), "denominator": den.tolist()})

tfs = {
    "second_order": ([1.0], [1.0, 0.4, 4.0]),
    "proper": ([2.0, 3.0, 1.0], [1.0, 5.0, 6.0]),
    "non_monic": ([3.0, -1.0], [2.0, 1.0, 0.5, 0.25]),
    "leading_zero_num": ([0.0, 0.0, 1.0, 2.0], [1.0, 3.0, 3.0, 1.0]),
}
for name, (num, den) in tfs.items():
    A, B, C, D = signal.tf2ss(num, den)
    out["tf2ss"].append({"name": name, "numerator": num, "denominator": den,
                         "system": sysdict(A, B, C, D)})

freqs_hz = np.array([0.0, 0.01, 0.1, 0.3, 1.0, 2.5, 10.0, 40.0])
for name in ("msd", "mimo3x2x2", "mimo4x1x3"):
    A, B, C, D = continuous[name]
    for Ts in (0.0, 0.01):
        if Ts == 0.0:
            sys = (A, B, C, D)
        else:
            Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), Ts, method="zoh")
            sys = (Ad, Bd, Cd, Dd)
        p, m = sys[3].shape
        G = np.zeros((len(freqs_hz), p, m), dtype=complex)
        for i in range(p):
            for j in range(m):
                channel = (sys[0], sys[1][:, j:j + 1], sys[2][i:i + 1, :], sys[3][i:i + 1, j:j + 1])
                if Ts == 0.0:
                    _, g = signal.freqresp(channel, w=2 * np.pi * freqs_hz)
                else:
                    _, g = signal.dfreqresp(channel + (Ts,), w=2 * np.pi * freqs_hz * Ts)
                G[:, i, j] = g
        S = np.zeros_like(G)
        for k, f in enumerate(freqs_hz):
            s = np.exp(2j * np.pi * f * Ts) if Ts > 0 else 2j * np.pi * f
            S[k] = sys[2] @ np.linalg.solve(s * np.eye(sys[0].shape[0]) - sys[0], sys[1]) + sys[3]
        out["freqresp"].append({
            "name": name, "system": sysdict(*sys, Ts), "frequencies_hz": freqs_hz.tolist(),
            "response_re": G.real.tolist(), "response_im": G.imag.tolist(),
            "solve_re": S.real.tolist(), "solve_im": S.imag.tolist()})

for name in ("msd", "mimo3x2x2", "mimo5x3x2"):
    A, B, C, D = continuous[name]
    Ts = 0.02
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), Ts, method="zoh")
    n, m = Bd.shape
    N = 60
    u = rng.standard_normal((N, m))
    x0 = rng.standard_normal(n)
    _, y, x = signal.dlsim((Ad, Bd, Cd, Dd, Ts), u, x0=x0)
    x_final = Ad @ x[-1] + Bd @ u[-1]
    out["dlsim"].append({"name": name, "system": sysdict(Ad, Bd, Cd, Dd, Ts), "u": mat(u),
                         "x0": x0.tolist(), "y": mat(y), "x_final": x_final.tolist()})
    K = 12
    h = np.zeros((K + 1, Cd.shape[0], m))
    for j in range(m):
        _, (yj,) = signal.dimpulse((Ad, Bd[:, j:j + 1], Cd, Dd[:, j:j + 1], Ts), n=K + 1)
        h[:, :, j] = yj
    out["markov"].append({"name": name, "system": sysdict(Ad, Bd, Cd, Dd, Ts), "K": K,
                          "h": h.tolist()})

for name, (A, B, C, D) in siso.items():
    num, den = signal.ss2tf(A, B, C, D)
    num = num.ravel()
    # ss2tf leaves round-off (~1e-16) where the leading coefficients cancel.
    num[np.abs(num) < 1e-12 * np.abs(num).max()] = 0.0
    num = np.trim_zeros(num, "f")
    out["poles_zeros"].append({"name": name, "system": sysdict(A, B, C, D),
                               "poles": cplx(np.linalg.eigvals(A)), "zeros": cplx(np.roots(num))})
for name in ("mimo3x2x2", "mimo5x3x2_square"):
    if name == "mimo3x2x2":
        A, B, C, D = continuous[name]
    else:
        A, B, C, D = stable_random(5, 3, 3)
    zeros = np.linalg.eigvals(A - B @ np.linalg.solve(D, C))
    out["poles_zeros"].append({"name": name, "system": sysdict(A, B, C, D),
                               "poles": cplx(np.linalg.eigvals(A)), "zeros": cplx(zeros)})

path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lti_reference.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
    f.write("\n")
print("wrote", path)
