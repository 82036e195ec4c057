"""The workflow functions of `import ilc` against the `ilc` command."""

import json
import os
import subprocess

import numpy as np
import pytest
import scipy.signal

import ilc
from conftest import strip_timings


def read_json(path):
    with open(path) as f:
        return json.load(f)


def test_lti_dict_equals_the_command_summary(lti_config, tmp_path, ilc_binary):
    """ilc.lti(dict) returns what `ilc lti FILE --out DIR` writes to
    summary.json (the same numbers; timings and the files' records aside)."""
    config_file = tmp_path / "config.json"
    config_file.write_text(json.dumps(lti_config))
    subprocess.run([ilc_binary, "lti", str(config_file), "--out", str(tmp_path / "cli"), "-q"],
                   check=True, capture_output=True)
    written = read_json(tmp_path / "cli" / "summary.json")
    result = ilc.lti(lti_config)
    for key in ("error_norms", "error_rms", "correction_norms", "termination", "trials_run"):
        assert result[key] == written[key], key
    assert strip_timings({k: v for k, v in result.items() if k != "config"}) == strip_timings(
        {k: v for k, v in written.items() if k != "config"})
    # e_j of the last trial as an array, |e_j| as in the summary.
    errors = result.logs["errors"]
    assert len(errors) == 5 and errors[-1].shape == (200, 1)
    assert np.linalg.norm(errors[-1]) == pytest.approx(result["error_norms"][-1], rel=1e-12)


def test_lti_writes_files_only_with_out(lti_config, tmp_path):
    before = set(os.listdir(tmp_path))
    result = ilc.lti(lti_config)
    assert set(os.listdir(tmp_path)) == before
    ilc.lti(lti_config, out=tmp_path / "run")
    written = read_json(tmp_path / "run" / "summary.json")
    assert written["error_norms"] == result["error_norms"]
    assert (tmp_path / "run" / "errors.csv").exists()


def test_bad_config_key_is_a_value_error_with_the_field(lti_config, tmp_path):
    lti_config["law"]["gian"] = 1.0
    with pytest.raises(ValueError, match=r"unknown key 'law.gian'"):
        ilc.lti(lti_config)
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nplant: {A: [[1]], B: [[1]], C: [[1]], Ts: 0.01}\ntrials: many\n")
    with pytest.raises(ValueError, match=r"bad.yaml:\d+: .*"):
        ilc.lti(str(path))


def test_diverging_law_raises_computation_error_with_the_summary(lti_config):
    lti_config["law"] = {"type": "gradient", "step": 1e3}
    lti_config["trials"] = 50
    with pytest.raises(ilc.ComputationError, match="diverged") as info:
        ilc.lti(lti_config)
    assert isinstance(info.value, RuntimeError)
    assert info.value.summary["termination"] == "diverged"
    assert info.value.summary["trials_run"] < 50


def test_simulate_equals_the_command_summary(tmp_path, ilc_binary):
    subprocess.run([ilc_binary, "simulate", "--seed", "3", "--height", "3.1", "--out",
                    str(tmp_path / "cli"), "-q"], check=True, capture_output=True)
    written = read_json(tmp_path / "cli" / "summary.json")
    result = ilc.simulate(seed=3, height=3.1)
    assert strip_timings(dict(result)) == strip_timings(written)
    log = result.logs["log"]
    assert "t" in log and log["t"].shape[0] == result["samples"]


def test_simulate_option_errors_name_the_option():
    with pytest.raises(ValueError, match="unknown option 'heigth'"):
        ilc.simulate(heigth=3.0)
    with pytest.raises(ValueError, match="option 'seed' expects an integer"):
        ilc.simulate(seed=1.5)
    with pytest.raises(ValueError, match=r"9(\.0)? m is outside"):
        ilc.simulate(height=9.0)


def test_filter_equals_scipy_and_keeps_other_columns(tmp_path):
    t = np.arange(400) * 1e-3
    rng = np.random.default_rng(0)
    log = {"t": t, "a": rng.normal(size=400), "b": rng.normal(size=400)}
    out = ilc.filter(log, "a", lowpass=20.0, order=4, zero_phase=True, out=tmp_path / "f.csv")
    sos = scipy.signal.butter(4, 20.0, fs=1000.0, output="sos")
    np.testing.assert_allclose(out["a"], scipy.signal.sosfiltfilt(sos, log["a"]), atol=1e-11)
    np.testing.assert_array_equal(out["b"], log["b"])
    back = ilc._core.read_log(str(tmp_path / "f.csv"))
    np.testing.assert_allclose(back["a"], out["a"], rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="Nyquist"):
        ilc.filter(log, ["a"], lowpass=600.0)
    with pytest.raises(ValueError, match="no column 'c'"):
        ilc.filter(log, ["c"], lowpass=10.0)


RIGID_LOG = os.path.join(os.path.dirname(__file__), "..", "identification", "data",
                         "rigid_drive.csv")


def test_identify_dict_recovers_the_rigid_drive(tmp_path):
    """The reference log of tests/identification/data (made with J = 0.05,
    d = 0.2, f_c = 0.5, tau_0 = 0.3): estimates within 1 %, and parameters.json
    as `ilc identify` writes it."""
    config = {
        "logs": {"estimation": [os.path.abspath(RIGID_LOG)]},
        "columns": {"input": {"name": "u", "unit": "N m"},
                    "outputs": [{"name": "q", "scale": 1.0, "unit": "rad"}]},
        "model": {"kind": "rigid", "friction_velocity_scale": 0.01},
        "parameters": {"J": {"value": 0.08, "lower": 0.0}, "d": 0.1, "f_c": {"value": 0.2},
                       "tau_0": {"value": 0.0, "scale": 1.0}},
        "estimator": {"method": "output_error", "shooting_interval": 100},
    }
    result = ilc.identify(config, out=tmp_path / "id")
    for name, truth in (("J", 0.05), ("d", 0.2), ("f_c", 0.5), ("tau_0", 0.3)):
        assert result["parameters"][name]["estimate"] == pytest.approx(truth, rel=0.01), name
    assert result == read_json(tmp_path / "id" / "parameters.json")
    assert "fit_rigid_drive" in result.logs
    config["parameters"]["J"]["lower"] = 1.0
    with pytest.raises(ValueError, match=r"parameters.J"):
        ilc.identify(config)


def test_update_equals_the_command(tmp_path, ilc_binary):
    """reproduce_paper's design, a simulated trial, one update: the
    corrections equal those of `ilc update` on the same files."""
    ilc.reproduce_paper(iterations=0, out=tmp_path / "design")
    ilc.simulate(seed=1, out=tmp_path / "trial0")
    design = tmp_path / "design" / "design.yaml"
    log = tmp_path / "trial0" / "log.csv"
    subprocess.run([ilc_binary, "update", "--design", str(design), "--log", str(log), "--out",
                    str(tmp_path / "cli")], check=True, capture_output=True)
    result = ilc.update(design, log)
    expected = ilc._core.read_log(str(tmp_path / "cli" / "corrections.csv"))
    assert list(result.logs["corrections"]) == list(expected)
    for name, column in expected.items():
        np.testing.assert_array_equal(result.logs["corrections"][name], column)
    assert result.state == read_json(tmp_path / "cli" / "state.json")
    assert result["trial"] == 0 and len(result["error_rms"]) == 2


def test_the_gil_is_released_while_a_workflow_runs(lti_config):
    """A sandbox run of about 0.6 s in a thread leaves the interpreter to
    the main thread: its loop never stalls for the length of the run."""
    import threading
    import time
    lti_config["trials"] = 3000
    start = time.perf_counter()
    ilc.lti(lti_config)
    alone = time.perf_counter() - start
    lti_config["trials"] = max(3000, int(3000 * 0.6 / alone))
    worker = threading.Thread(target=ilc.lti, args=(lti_config,))
    stamps = [time.perf_counter()]
    worker.start()
    while worker.is_alive():
        sum(range(1000))
        stamps.append(time.perf_counter())
    worker.join()
    run = stamps[-1] - stamps[0]
    assert run > 0.3
    assert max(b - a for a, b in zip(stamps, stamps[1:])) < 0.5 * run
