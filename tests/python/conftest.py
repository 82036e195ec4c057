"""Shared fixtures of the Python tests (run by CTest with
PYTHONPATH=<build>/python and ILC_BINARY=<build>/apps/ilc)."""

import os

import numpy as np
import pytest

# The non-minimum-phase plant of examples/lti/nmp_norm_optimal.yaml:
# P(z) = 0.5 (z - 1.5)(z - 0.3) / ((z - 0.8)(z^2 - z + 0.34)), Ts = 0.01 s.
NMP = {
    "A": [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]],
    "B": [[1], [0], [0]],
    "C": [[0.5, -0.9, 0.225]],
    "D": [[0]],
    "Ts": 0.01,
}


def smooth_step(samples, ts):
    """A smooth 0 -> 1 move over the middle half of the trial."""
    t = np.arange(samples) * ts
    s = np.clip((t - 0.25 * t[-1]) / (0.5 * t[-1]), 0.0, 1.0)
    return t, 10 * s**3 - 15 * s**4 + 6 * s**5


@pytest.fixture(scope="session")
def reference_csv(tmp_path_factory):
    """A reference CSV of 200 samples at 0.01 s (t, y)."""
    folder = tmp_path_factory.mktemp("reference")
    t, r = smooth_step(200, NMP["Ts"])
    path = folder / "reference.csv"
    with open(path, "w") as f:
        f.write("t,y\n")
        for tk, rk in zip(t, r):
            f.write(f"{tk!r},{rk!r}\n")
    return str(path)


@pytest.fixture()
def lti_config(reference_csv):
    """A small sandbox configuration: norm-optimal ILC on the NMP plant."""
    return {
        "name": "nmp_small",
        "plant": dict(NMP),
        "reference": reference_csv,
        "reference_inputs": [],
        "correction_inputs": [0],
        "trials": 5,
        "law": {"type": "norm-optimal", "Q": 1, "R": 0, "S": 0.001, "backend": "riccati"},
    }


@pytest.fixture(scope="session")
def ilc_binary():
    path = os.environ.get("ILC_BINARY")
    if not path or not os.path.exists(path):
        pytest.skip("ILC_BINARY not set (run through CTest)")
    return path


TIMING_KEYS = ("files", "plots", "plot", "report", "setup", "real_time_factor")


def strip_timings(value):
    """The summary without wall-clock times (keys ending in time_s, the
    one-line reports that quote them, the real-time factor) and without the
    written files' records."""
    if isinstance(value, dict):
        return {k: strip_timings(v) for k, v in value.items()
                if not (k.endswith("time_s") or k in TIMING_KEYS)}
    if isinstance(value, list):
        return [strip_timings(v) for v in value]
    return value
