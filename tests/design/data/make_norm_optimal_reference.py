#!/usr/bin/python3
"""Reference data for tests/design/norm_optimal_reference_test.cpp.

Builds a seeded random stable discrete MIMO model (n = 5 states, m = 2
inputs, p = 2 outputs, D = 0 and C B = 0 so the relative degree is 2, input
delay 1), its lifted matrix G from the Markov parameters computed with
scipy.signal.dimpulse, and the norm-optimal update

    du = argmin ||e - G_w du||_Q^2 + ||du||_S^2 + ||u + du||_R^2

over the shifted window (outputs s..N-1, inputs 0..N-s-1, s = r + d) with
numpy's dense least squares. Writes norm_optimal_reference.txt:

    line 1: n m p N d
    then A, B, C, D row by row, u (N m), e (N p), q (p), s (m), r (m),
    G (N p x N m, row by row), du (N - s) m
"""
import os

import numpy as np
from scipy import signal

rng = np.random.default_rng(20240611)
n, m, p, N, d = 5, 2, 2, 40, 1

# Stable A: random orthogonal times radii < 1.
Qo, _ = np.linalg.qr(rng.standard_normal((n, n)))
A = Qo @ np.diag(rng.uniform(0.3, 0.9, n)) @ Qo.T + 0.05 * rng.standard_normal((n, n))
assert max(abs(np.linalg.eigvals(A))) < 1.0
B = rng.standard_normal((n, m))
C = rng.standard_normal((p, n))
# Relative degree 2: project C onto the complement of range(B).
Ub, _, _ = np.linalg.svd(B, full_matrices=True)
P_perp = Ub[:, m:] @ Ub[:, m:].T
C = C @ P_perp
assert np.abs(C @ B).max() < 1e-12 and np.abs(C @ A @ B).max() > 1e-3
D = np.zeros((p, m))
r = 2
s = r + d

# Markov parameters h_j (p x m) from scipy: response to a unit pulse on input c.
h = np.zeros((N, p, m))
_, responses = signal.dimpulse((A, B, C, D, 1.0), n=N)  # one (N, p) array per input
for c in range(m):
    h[:, :, c] = responses[c]
G = np.zeros((N * p, N * m))
for k in range(N):
    for i in range(N):
        lag = k - (i + d)
        if lag >= 0:
            G[k * p:(k + 1) * p, i * m:(i + 1) * m] = h[lag]

u = rng.standard_normal(N * m)
e = rng.standard_normal(N * p)
q = np.array([1.0, 2.5])
sw = np.array([0.1, 0.05])
rw = np.array([0.01, 0.02])

Gw = G[s * p:, :(N - s) * m]
ew = e[s * p:]
uw = u[:(N - s) * m]
sq = np.sqrt(np.tile(q, N - s))
ss = np.sqrt(np.tile(sw, N - s))
sr = np.sqrt(np.tile(rw, N - s))
# Stacked least squares: [sqrt(Q) Gw; sqrt(S); sqrt(R)] du ~ [sqrt(Q) ew; 0; -sqrt(R) uw]
M = np.vstack([sq[:, None] * Gw, np.diag(ss), np.diag(sr)])
b = np.concatenate([sq * ew, np.zeros_like(ss), -sr * uw])
du, *_ = np.linalg.lstsq(M, b, rcond=None)

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "norm_optimal_reference.txt")
with open(out, "w") as f:
    f.write(f"{n} {m} {p} {N} {d}\n")
    for X in (A, B, C, D):
        for row in X:
            f.write(" ".join(f"{v:.17g}" for v in row) + "\n")
    for v in (u, e, q, sw, rw):
        f.write(" ".join(f"{x:.17g}" for x in v) + "\n")
    for row in G:
        f.write(" ".join(f"{v:.17g}" for v in row) + "\n")
    f.write(" ".join(f"{x:.17g}" for x in du) + "\n")
print("wrote", out)
