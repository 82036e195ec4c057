#!/usr/bin/env python3
"""Reference results for tests/core/log_decimate_test.cpp.

DecimateLog's documented choice, written with scipy.signal:
    sos = butter(order, cutoff_fraction / factor, output="sos")
    y = sosfiltfilt(sos, x, axis=0)[::factor]     (non-time columns)
    t[::factor]                                   (time, and unfiltered columns)
Writes, next to this script:
    log_decimate_input.csv   1003 samples at 4 ms: t, q_1, tau_1, mode
    log_decimate_k4.csv      factor 4, order 8, cutoff 0.8, every column filtered
    log_decimate_k5.csv      factor 5, order 4, cutoff 0.5, 'mode' only sliced
in the CSV format of ilc::ReadLog (values with repr(), round-trip exact).
Run with /usr/bin/python3 make_log_decimate_reference.py
(scipy 1.10.1, numpy 1.24 were used for the committed files).
"""
import os

import numpy as np
import scipy
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
HEADER = "t[s],q_1[rad],tau_1[N m],mode"


def write(name, columns, comment):
    with open(os.path.join(HERE, name), "w") as f:
        f.write("# %s\n# made by make_log_decimate_reference.py with scipy %s, numpy %s\n"
                % (comment, scipy.__version__, np.__version__))
        f.write(HEADER + "\n")
        for row in np.column_stack(columns):
            f.write(",".join(repr(float(v)) for v in row) + "\n")


N, H = 1003, 0.004
rng = np.random.default_rng(20240612)
t = np.arange(N) * H
# Slow motion plus content above the new Nyquist frequencies (31.25 Hz at
# factor 4, 25 Hz at factor 5) that must not alias into the result.
q = 0.5 * np.sin(2 * np.pi * 1.3 * t) + 0.05 * np.sin(2 * np.pi * 40.0 * t) \
    + 0.01 * rng.standard_normal(N)
tau = 3.0 + 2.0 * np.cos(2 * np.pi * 0.7 * t) + 0.3 * np.sin(2 * np.pi * 55.0 * t) \
    + 0.05 * rng.standard_normal(N)
mode = np.floor(t / 1.5)
write("log_decimate_input.csv", [t, q, tau, mode], "DecimateLog input: 1003 samples at 4 ms")

signals = np.column_stack([q, tau, mode])
sos = signal.butter(8, 0.8 / 4, output="sos")
y = signal.sosfiltfilt(sos, signals, axis=0)[::4]
write("log_decimate_k4.csv", [t[::4], y[:, 0], y[:, 1], y[:, 2]],
      "factor 4, Butterworth order 8, cutoff 0.8 x new Nyquist, all columns filtered")

sos = signal.butter(4, 0.5 / 5, output="sos")
y = signal.sosfiltfilt(sos, signals[:, :2], axis=0)[::5]
write("log_decimate_k5.csv", [t[::5], y[:, 0], y[:, 1], mode[::5]],
      "factor 5, Butterworth order 4, cutoff 0.5 x new Nyquist, 'mode' unfiltered")
