"""Sweeps on Dask: records equal to the serial calls, no point lost or
duplicated when a worker dies, resume, failed points, bad input."""

import copy
import json
import os
import pathlib
import signal
import subprocess

import pytest

import ilc
from conftest import strip_timings
from ilc.sweep import SweepError, _connect


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster of 2 worker processes (one thread each) for the module."""
    client, local = _connect(2, None)
    yield client, local
    client.close()
    local.close()


def lti_spec(config, grid):
    return {"command": "lti", "base": config, "grid": grid,
            "columns": {"final_rms": "error_rms[-1]"}}


def assert_equal_to_serial(spec, records):
    p = ilc.sweep_plan(spec)
    assert len(records) == len(p.points)
    for point, record in zip(p.points, records):
        assert record["params"] == point
        assert strip_timings(record["result"]) == strip_timings(ilc.sweep_point(p, point))


def test_grid_records_equal_the_serial_calls(lti_config, cluster):
    client, _ = cluster
    # One thread per worker process, single-threaded BLAS.
    assert set(client.nthreads().values()) == {1}
    assert set(client.run(lambda: os.environ.get("OPENBLAS_NUM_THREADS")).values()) == {"1"}
    spec = lti_spec(lti_config, {"law.S": [1e-3, 1e-2], "trials": [2, 4]})
    records = ilc.sweep(spec, client=client)
    assert [r["params"] for r in records] == [
        {"law.S": 1e-3, "trials": 2}, {"law.S": 1e-3, "trials": 4},
        {"law.S": 1e-2, "trials": 2}, {"law.S": 1e-2, "trials": 4}]
    assert_equal_to_serial(spec, records)
    # ...and the serial call is the lti run of the changed configuration.
    changed = copy.deepcopy(lti_config)
    changed["law"]["S"] = 1e-2
    changed["trials"] = 4
    assert records[3]["result"]["error_rms"] == ilc.lti(changed)["error_rms"]


def test_monte_carlo_draws_are_reproducible(lti_config):
    spec = {"command": "lti", "base": lti_config, "samples": 6, "seed": 4,
            "distributions": {"law.S": {"uniform": [1e-3, 1e-2]},
                              "plant.A[0][0]": {"scale": [0.99, 1.01]}}}
    first, second = ilc.sweep_plan(spec).points, ilc.sweep_plan(copy.deepcopy(spec)).points
    assert first == second and len(first) == 6
    assert all(1e-3 <= p["law.S"] <= 1e-2 for p in first)
    assert all(abs(p["plant.A[0][0]"] / 1.8 - 1) <= 0.01 + 1e-15 for p in first)
    assert len({p["law.S"] for p in first}) == 6


def test_a_killed_worker_loses_and_duplicates_no_point(lti_config, cluster, tmp_path):
    """Kill one of the two worker processes in the middle of a sweep: Dask
    runs its points again, the client records each point once."""
    client, _ = cluster
    lti_config["trials"] = 1500  # about 0.2 s a point
    spec = lti_spec(lti_config, {"law.S": [1e-3 * (1 + i) for i in range(12)]})
    pids = list(client.run(os.getpid).values())
    assert len(pids) == 2
    arrived = []
    killed = []

    def on_record(record):
        arrived.append(record["params"]["law.S"])
        if len(arrived) == 3 and not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    out = tmp_path / "sweep"
    records = ilc.sweep(spec, client=client, out=out, on_record=on_record)
    assert killed
    assert sorted(arrived) == sorted(set(arrived)) and len(arrived) == 12
    files = sorted(os.listdir(out / "points"))
    assert len(files) == 12
    assert [json.loads((out / "points" / f).read_text())["index"] for f in files] == list(
        range(12))
    assert all("error" not in r for r in records)
    assert_equal_to_serial(spec, records)
    client.wait_for_workers(2, timeout=60)


def test_resume_runs_only_the_missing_points(lti_config, cluster, tmp_path):
    client, _ = cluster
    spec = lti_spec(lti_config, {"law.S": [1e-3, 2e-3, 3e-3, 4e-3]})
    out = tmp_path / "sweep"
    first = ilc.sweep(spec, client=client, out=out)
    os.remove(out / "points" / "p00001.json")
    os.remove(out / "points" / "p00003.json")
    kept = (out / "points" / "p00000.json").read_text()
    ran = []
    again = ilc.sweep(spec, client=client, out=out, on_record=lambda r: ran.append(r["index"]))
    assert sorted(ran) == [1, 3]
    assert (out / "points" / "p00000.json").read_text() == kept
    assert strip_timings(again) == strip_timings(first)
    table = (out / "table.csv").read_text().splitlines()
    assert table[0] == "point,status,law.S,final_rms" and len(table) == 5
    assert (out / "sweep.png").stat().st_size > 0
    # A finished sweep needs no cluster at all.
    assert strip_timings(ilc.sweep(spec, out=out, scheduler="tcp://127.0.0.1:9")) == \
        strip_timings(first)


def test_a_failed_point_is_recorded_and_the_sweep_goes_on(lti_config, cluster, tmp_path):
    client, _ = cluster
    lti_config["law"] = {"type": "gradient", "step": 0.01}
    lti_config["trials"] = 30
    spec = lti_spec(lti_config, {"law.step": [0.01, 1e3, 0.02]})
    out = tmp_path / "sweep"
    records = ilc.sweep(spec, client=client, out=out)
    assert records[0]["result"] is not None and records[2]["result"] is not None
    assert records[1]["result"] is None and "diverged" in records[1]["error"]
    saved = json.loads((out / "points" / "p00001.json").read_text())
    assert saved["status"] == "failed" and "diverged" in saved["error"]


@pytest.mark.parametrize("change, message", [
    (lambda s: s["grid"].update({"law.gian": [1.0]}), r"parameter 'law.gian'.*no key 'gian'"),
    (lambda s: s["grid"].update({"law.S": ["big"]}), r"parameter 'law.S': value 'big' is a string"),
    (lambda s: s.update({"grids": {}}), r"unknown key 'grids'"),
])
def test_bad_specifications_name_the_key(lti_config, change, message):
    spec = lti_spec(lti_config, {"law.S": [1e-3]})
    change(spec)
    with pytest.raises(SweepError, match=message):
        ilc.sweep(spec)


def test_oversized_sweeps_are_refused_before_any_point(lti_config):
    # 10^9 Monte Carlo points (a hang while drawing them) and a 10^8-point
    # grid, both refused with the limit; the limit itself is a number the
    # message states.
    spec = lti_spec(lti_config, {"law.S": [1e-3]})
    del spec["grid"]
    spec.update({"samples": 10**9, "distributions": {"law.S": {"uniform": [0.0, 1.0]}}})
    with pytest.raises(SweepError, match=r"'samples' = 1000000000 points, more than the 1000000"):
        ilc.sweep_plan(spec)
    grid = lti_spec(lti_config, {"law.S": [float(i) for i in range(10000)],
                                 "trials": list(range(1, 10001))})
    with pytest.raises(SweepError, match=r"grid: 100000000 points, more than the 1000000"):
        ilc.sweep_plan(grid)


def test_a_spec_file_at_fault_is_named(tmp_path):
    # Found by tests/hostile/run_hostile.py: the messages named no file.
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(SweepError, match=r"sweep specification .*empty\.yaml: expected a map"):
        ilc.sweep_plan(str(empty))
    bad = tmp_path / "bad.yaml"
    bad.write_text("command: lti\n")
    with pytest.raises(SweepError, match=r"sweep specification .*bad\.yaml: an lti sweep needs"):
        ilc.sweep_plan(str(bad))


def test_robot_parameters_and_options_are_checked():
    with pytest.raises(SweepError, match=r"robot.inertia.link2.izz.*no key 'izz'"):
        ilc.sweep_plan({"command": "simulate", "samples": 2,
              "distributions": {"robot.inertia.link2.izz": {"scale": [0.9, 1.1]}}})
    with pytest.raises(SweepError, match=r"simulate has no option 'hieght'"):
        ilc.sweep_plan({"command": "simulate", "grid": {"hieght": [3.1]}})
    p = ilc.sweep_plan({"command": "simulate", "samples": 3, "seed": 1,
              "distributions": {"robot.inertia.link2.izz_kgm2": {"scale": [0.9, 1.1]}}})
    assert all(54 <= q["robot.inertia.link2.izz_kgm2"] <= 66 for q in p.points)


def test_unreachable_scheduler_and_foreign_out_fail_before_any_point(lti_config, tmp_path):
    spec = lti_spec(lti_config, {"law.S": [1e-3]})
    with pytest.raises(SweepError, match=r"tcp://127.0.0.1:9"):
        ilc.sweep(spec, scheduler="tcp://127.0.0.1:9", out=tmp_path / "a", connect_timeout=1)
    assert not (tmp_path / "a").exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text("{}")
    with pytest.raises(SweepError, match="not a sweep"):
        ilc.sweep(spec, out=other)


def test_ilc_sweep_command(lti_config, tmp_path, ilc_binary):
    """`ilc sweep` passes the sweep's exit code through: 2 when a point
    failed (recorded, the others ran), 1 for an --out holding another sweep
    and for a spec naming a missing key, 3 for an --out below a file."""
    lti_config["law"] = {"type": "gradient", "step": 0.01}
    lti_config["trials"] = 20
    spec = lti_spec(lti_config, {"law.step": [0.01, 1e3]})
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    out = tmp_path / "out"
    done = subprocess.run([ilc_binary, "sweep", str(path), "--out", str(out), "--workers", "1",
                           "-q"], capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert len(os.listdir(out / "points")) == 2
    table = (out / "table.csv").read_text().splitlines()
    assert table[1].split(",")[1] == "ok" and table[2].split(",")[1] == "failed"
    assert "diverged" in done.stdout
    spec["grid"]["law.step"] = [5e-3]
    path.write_text(json.dumps(spec))
    other = subprocess.run([ilc_binary, "sweep", str(path), "--out", str(out), "-q"],
                           capture_output=True, text=True)
    assert other.returncode == 1 and "holds another sweep" in other.stderr
    blocker = tmp_path / "file"
    blocker.write_text("")
    unwritable = subprocess.run([ilc_binary, "sweep", str(path), "--out", str(blocker / "o"),
                                 "-q"], capture_output=True, text=True)
    assert unwritable.returncode == 3 and "is a file" in unwritable.stderr
    spec["grid"] = {"law.nope": [1]}
    path.write_text(json.dumps(spec))
    bad = subprocess.run([ilc_binary, "sweep", str(path), "--out", str(tmp_path / "b"), "-q"],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and "law.nope" in bad.stderr


def test_robot_sweep_point_is_the_simulate_call_on_the_changed_file(cluster):
    """A simulate sweep over a robot parameter and the seed: each record is
    ilc.simulate with the options given (the rest at the command's
    defaults) on a copy of the parameter file holding the drawn value."""
    from ilc.sweep import _load_file
    client, _ = cluster
    spec = {"command": "simulate", "base": {"height": 3.1}, "samples": 2, "seed": 5,
            "distributions": {"robot.torsion.k3_nm_per_rad": {"scale": [0.9, 1.1]},
                              "seed": {"integers": [1, 100]}}}
    records = ilc.sweep(spec, client=client)
    shipped = pathlib.Path(__file__).resolve().parents[2] / "data" / "robots" / "lcd_robot.yaml"
    shipped_k3 = _load_file(str(shipped))["torsion"]["k3_nm_per_rad"]
    for record in records:
        params = record["result"]["options"]["params"]
        value = record["params"]["robot.torsion.k3_nm_per_rad"]
        assert _load_file(params)["torsion"]["k3_nm_per_rad"] == value
        assert abs(value / shipped_k3 - 1) <= 0.1
        serial = ilc.simulate(height=3.1, seed=record["params"]["seed"], params=params)
        assert strip_timings(record["result"]) == strip_timings(dict(serial))
    assert records[0]["result"]["tip_x_rms_mm"] != records[1]["result"]["tip_x_rms_mm"]


def test_workers_keep_glibc_dynamic_mmap_threshold(cluster):
    """Dask's Nanny would start the workers with MALLOC_TRIM_THRESHOLD_=65536
    (its distributed.nanny.pre-spawn-environ), which turns off glibc's
    dynamic mmap threshold and nearly doubles a point's CPU time (an LTI
    point of 88,584 samples a trial: 0.35 -> 0.65 s); the sweep's cluster
    starts them without it."""
    import distributed
    import yaml
    client, _ = cluster
    shipped = yaml.safe_load(open(os.path.join(os.path.dirname(distributed.__file__),
                                               "distributed.yaml")))
    # What an unmodified Nanny would set (so that this test can fail).
    assert "MALLOC_TRIM_THRESHOLD_" in shipped["distributed"]["nanny"]["pre-spawn-environ"]
    values = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert len(values) == 2 and all(v is None for v in values.values())
