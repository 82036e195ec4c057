"""The workflows of the ``ilc`` command as Python functions.

Each mirrors one command: the same configuration schema or option names
(``--tracker-noise`` is ``tracker_noise=``), the same checks and messages,
the same summary. The summary comes back as a :class:`Result` (a dict equal
to what the command's summary.json or parameters.json holds, without the
``files`` and ``plots`` records of the written files); ``Result.logs``
holds the logs as dicts of numpy arrays. Files are written only when
``out=`` is given.
"""

import json
import os
import tempfile

import numpy as np

from . import _core

__all__ = ["Result", "lti", "identify", "simulate", "update", "filter", "reproduce_paper",
           "compare"]


class Result(dict):
    """A command's summary (a dict, as in summary.json) with its logs.

    ``logs`` maps a log's name to {column: 1-D numpy array} (or, for the LTI
    sandbox, ``errors`` and ``corrections`` to lists of N x p / N x c
    arrays, one per trial). It is not part of the dict, so a Result equals
    the summary read back from summary.json.
    """

    def __init__(self, summary, logs=None):
        super().__init__(summary)
        self.logs = logs if logs is not None else {}


def _out(out):
    return "" if out is None else os.fspath(out)


def _config_text(config, base_dir, what):
    """(text, file) for _core: a path is read by the C++ parser; a dict is
    passed as JSON text named '<what config>' (relative paths in it are
    resolved against base_dir, by default the current folder)."""
    if isinstance(config, dict):
        def plain(value):
            if isinstance(value, np.ndarray):
                return value.tolist()
            if isinstance(value, np.generic):
                return value.item()
            if isinstance(value, os.PathLike):
                return os.fspath(value)
            raise ValueError(f"{what} config: {value!r} ({type(value).__name__}) is not a "
                             "number, string, list or dict")
        text = json.dumps(config, indent=1, default=plain)
        name = f"<{what} config>"
        file = os.path.join(os.fspath(base_dir), name) if base_dir is not None else name
        return text, file
    if isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
        if not os.path.isfile(path):
            raise ValueError(f"{what}: config {path}: no such file")
        return "", path
    raise ValueError(f"{what}: config must be a dict or a path, got {type(config).__name__}")


def lti(config, out=None, base_dir=None):
    """``ilc lti CONFIG --out DIR``: a learning law on an LTI plant
    (docs/lti-sandbox.md). Returns summary.json's content; ``logs`` holds
    ``errors`` (e_j, N x p) and ``corrections`` (u_j, N x c) per trial.
    Raises ilc.ComputationError when the law failed or the error diverged
    (after writing the outputs that record it)."""
    text, file = _config_text(config, base_dir, "lti")
    summary, completed, report, errors, corrections = _core.lti(text, file, _out(out))
    result = Result(json.loads(summary), {"errors": errors, "corrections": corrections})
    if not completed:
        error = _core.ComputationError(report)
        error.summary = result
        raise error
    return result


def simulate(out=None, **options):
    """``ilc simulate``: one closed-loop run of the simulated robot
    (docs/robot.md). Options as the command's (height, payload, task,
    params, seed, tracker_noise, link_counts, link_resolution, corrections,
    excite, signal, amplitude, f_min, f_max, duration, ramp, components,
    extension). ``logs['log']`` is log.csv."""
    summary, log = _core.simulate(options, _out(out))
    return Result(json.loads(summary), {"log": log})


def reproduce_paper(out=None, **options):
    """``ilc reproduce-paper``: the paper's serial ILC on the simulated robot.
    Options: iterations, heights, params, seed, tracker_noise, q_cutoff,
    q_order, gain, taper_start, taper_end. With one height the height's
    summary.json and ``logs['first']``, ``logs['last']`` (trials 0 and n);
    with several DIR/summary.json across the heights."""
    summary, logs = _core.reproduce_paper(options, _out(out))
    return Result(json.loads(summary), dict(logs))


def compare(out=None, **options):
    """``ilc compare``: norm-optimal ILC against the paper's scheme on the
    simulated robot. Options: heights, iterations, params, methods,
    s_weight, r_weight, error_filter, trust_factor, backend,
    constrained_backend, solver, shaper_height, seed, tracker_noise."""
    return Result(json.loads(_core.compare(options, _out(out))))


def update(design, log, state=None, out=None):
    """``ilc update --design D --log L [--state S] --out DIR``: one learning
    step between two trials. Returns the update's numbers; ``logs`` holds
    ``corrections`` (corrections.csv) and ``state`` the new learning state
    (state.json). Without ``out`` the files go to a temporary folder."""
    def run(folder):
        summary = _core.update(os.fspath(design), os.fspath(log),
                               "" if state is None else os.fspath(state), folder)
        result = Result({k: (v.tolist() if isinstance(v, np.ndarray) else v)
                         for k, v in summary.items()},
                        {"corrections": _core.read_log(os.path.join(folder, "corrections.csv"))})
        with open(os.path.join(folder, "state.json"), encoding="utf-8") as f:
            result.state = json.load(f)
        return result
    if out is not None:
        return run(os.fspath(out))
    with tempfile.TemporaryDirectory(prefix="ilc-update-") as folder:
        return run(os.path.join(folder, "out"))


def identify(config, out=None, base_dir=None):
    """``ilc identify CONFIG --out DIR`` (docs/identify.md): returns
    parameters.json's content; ``logs`` holds each fit_<log>.csv. Raises
    ilc.ComputationError when the final estimator failed."""
    text, file = _config_text(config, base_dir, "identify")

    def run(folder):
        ok, report = _core.identify(text, file, folder)
        with open(os.path.join(folder, "parameters.json"), encoding="utf-8") as f:
            result = Result(json.load(f))
        for name in sorted(os.listdir(folder)):
            if name.startswith("fit_") and name.endswith(".csv"):
                result.logs[name[:-4]] = _core.read_log(os.path.join(folder, name))
        if not ok:
            error = _core.ComputationError(report)
            error.summary = result
            raise error
        return result
    if out is not None:
        return run(os.fspath(out))
    with tempfile.TemporaryDirectory(prefix="ilc-identify-") as folder:
        return run(folder)


def filter(log, columns, lowpass, order=2, zero_phase=False, out=None, time_column="t"):
    """``ilc filter IN --out OUT --columns a,b --lowpass HZ --order K
    [--zero-phase]``: Butterworth low-pass of chosen columns of a log (a
    path, or a dict {column: array} with a time column), every other column
    unchanged. Returns the filtered log as {column: array}; writes it to
    ``out`` (CSV or .mat) when given."""
    source = "log"
    units = None
    if isinstance(log, (str, os.PathLike)):
        source = os.fspath(log)
        if out is not None and os.path.exists(out) and os.path.samefile(source, out):
            raise ValueError(f"--out {os.fspath(out)} is the input file; refusing to overwrite "
                             "it, choose another output path")
        units = _core.log_units(source)
        data = _core.read_log(source)
    elif isinstance(log, dict):
        data = {k: np.asarray(v, dtype=float) for k, v in log.items()}
    else:
        raise ValueError(f"filter: log must be a path or a dict of arrays, got {type(log).__name__}")
    if isinstance(columns, str):
        columns = [c.strip() for c in columns.split(",")]
    if not columns or any(not c for c in columns):
        raise ValueError(f"--columns: empty column name in '{','.join(columns)}'")
    for i, name in enumerate(columns):
        if name not in data:
            raise ValueError(f"{source}: --columns: no column '{name}' in the log; available: "
                             + ", ".join(data))
        if name == time_column:
            raise ValueError(f"{source}: --columns: '{name}' is the time column and cannot be "
                             "filtered")
        if name in columns[:i]:
            raise ValueError(f"--columns: column '{name}' is given twice")
    if not (isinstance(lowpass, (int, float)) and lowpass > 0):
        raise ValueError(f"--lowpass: expected a frequency in Hz > 0, got '{lowpass}'")
    if time_column not in data:
        raise ValueError(f"{source}: no time column '{time_column}'")
    t = data[time_column]
    sample_time = float(np.mean(np.diff(t)))
    rate = 1.0 / sample_time
    if not lowpass < 0.5 * rate:
        raise ValueError(f"{source}: --lowpass {lowpass:g} Hz must be below the Nyquist frequency "
                         f"{0.5 * rate:g} Hz of the log (sample time {sample_time:g} s)")
    sos = _core.butterworth(int(order), float(lowpass), rate)
    x = np.column_stack([data[c] for c in columns])
    y = sos.filtfilt(x) if zero_phase else sos.filter(x)
    filtered = dict(data)
    for j, name in enumerate(columns):
        filtered[name] = np.array(y[:, j])
    if out is not None:
        names = list(filtered)
        _core.write_log(os.fspath(out), names, units if units is not None else [""] * len(names),
                        np.column_stack([filtered[n] for n in names]), time_column)
    return filtered
