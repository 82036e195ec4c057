#!/usr/bin/env python3
"""Reference results of scipy.signal for tests/core/filter_*_test.cpp.

Writes filter_reference.txt next to this script: a sequence of blocks
    <name> <rows> <cols>
    <rows * cols values, row by row>
Values are printed with repr() (round-trip exact). Run with
    python3 make_filter_reference.py
(scipy 1.10.1, numpy 1.24 were used for the committed file).
"""
import os

import numpy as np
import scipy
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
blocks = []


def put(name, m):
    m = np.atleast_2d(np.asarray(m, dtype=float))
    blocks.append((name, m))


def signal_matrix(n, fs, columns):
    """Seeded noisy multi-sine test signal, n x columns."""
    rng = np.random.default_rng(20240611)
    t = np.arange(n) / fs
    cols = []
    for c in range(columns):
        cols.append(1.5 + 0.8 * np.sin(2 * np.pi * (3 + c) * t + 0.3 * c)
                    + 0.3 * np.sin(2 * np.pi * 60 * t) + 0.2 * rng.standard_normal(n))
    return np.column_stack(cols)


FS = 1000.0
N = 240
x = signal_matrix(N, FS, 2)
put("signal", x)

# Butterworth designs: (band, order, cutoff Hz, sample rate Hz).
cases = [("low", n, 50.0, FS) for n in range(1, 9)]
cases += [("high", n, 30.0, FS) for n in range(1, 9)]
cases += [("low", 5, 2.0, FS), ("low", 8, 2.0, FS), ("low", 3, 400.0, FS),
          ("high", 3, 400.0, FS), ("high", 5, 2.0, FS), ("low", 4, 7.5, 200.0)]
put("butter_cases", [[0 if b == "low" else 1, n, fc, fs] for b, n, fc, fs in cases])
freqs_unit = np.linspace(0.0, 0.5, 41)  # times fs
for i, (band, order, fc, fs) in enumerate(cases):
    sos = signal.butter(order, fc, btype=band, fs=fs, output="sos")
    name = "butter%d" % i
    put(name + "/sos", sos)
    f = np.concatenate([freqs_unit * fs, [fc]])
    _, h = signal.sosfreqz(sos, worN=f, fs=fs)
    put(name + "/freqz", np.column_stack([f, h.real, h.imag]))
    put(name + "/zi", signal.sosfilt_zi(sos).reshape(1, -1))
    put(name + "/sosfilt", signal.sosfilt(sos, x, axis=0))
    put(name + "/sosfiltfilt", signal.sosfiltfilt(sos, x, axis=0))
    if order <= 6:
        b, a = signal.sos2tf(sos)
        put(name + "/sos2tf_b", b)
        put(name + "/sos2tf_a", a)

# Pad options of sosfiltfilt on one design.
sos = signal.butter(4, 50.0, fs=FS, output="sos")
put("padding/even", signal.sosfiltfilt(sos, x, axis=0, padtype="even"))
put("padding/constant", signal.sosfiltfilt(sos, x, axis=0, padtype="constant", padlen=40))
put("padding/none", signal.sosfiltfilt(sos, x, axis=0, padtype=None))
put("padding/odd10", signal.sosfiltfilt(sos, x, axis=0, padlen=10))

# Transfer functions: Butterworth in (b, a) form and a general filter with
# a[0] != 1 and len(b) != len(a).
tf_cases = []
for order in range(1, 5):
    tf_cases.append(signal.butter(order, 50.0, fs=FS, output="ba"))
tf_cases.append((np.array([0.2, 0.3, -0.1]), np.array([2.0, -1.1, 0.3, 0.05])))
tf_cases.append((np.array([0.5, 0.25, 0.125, 0.0625]), np.array([1.0, -0.6])))
for i, (b, a) in enumerate(tf_cases):
    name = "tf%d" % i
    put(name + "/b", b)
    put(name + "/a", a)
    f = freqs_unit * FS
    _, h = signal.freqz(b, a, worN=f, fs=FS)
    put(name + "/freqz", np.column_stack([f, h.real, h.imag]))
    put(name + "/zi", signal.lfilter_zi(b, a))
    put(name + "/lfilter", signal.lfilter(b, a, x, axis=0))
    put(name + "/filtfilt", signal.filtfilt(b, a, x, axis=0))

# Smoothed derivatives: sosfiltfilt, then numpy.gradient (edge_order=2) for
# the first derivative and the 3-point stencil (4-point one-sided at the
# ends) for the second.
sos = signal.butter(4, 20.0, fs=FS, output="sos")
y = signal.sosfiltfilt(sos, x, axis=0)
dt = 1.0 / FS
d1 = np.gradient(y, dt, axis=0, edge_order=2)
d2 = np.empty_like(y)
d2[1:-1] = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2
d2[0] = (2 * y[0] - 5 * y[1] + 4 * y[2] - y[3]) / dt**2
d2[-1] = (2 * y[-1] - 5 * y[-2] + 4 * y[-3] - y[-4]) / dt**2
put("derivatives/value", y)
put("derivatives/first", d1)
put("derivatives/second", d2)

with open(os.path.join(HERE, "filter_reference.txt"), "w") as out:
    out.write("# made by make_filter_reference.py with scipy %s, numpy %s\n"
              % (scipy.__version__, np.__version__))
    for name, m in blocks:
        out.write("%s %d %d\n" % (name, m.shape[0], m.shape[1]))
        for row in m:
            out.write(" ".join(repr(float(v)) for v in row) + "\n")
