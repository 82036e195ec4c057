#!/usr/bin/env python3
"""Overhead and scaling of ilc.sweep on a Dask LocalCluster.

A point is an LTI sandbox run (norm-optimal ILC, Riccati, on the
non-minimum-phase plant of examples/lti/nmp_norm_optimal.yaml) of 20
trials whose reference length is calibrated so that one run takes about
--point-seconds (1 s) in this process: a summary of a few kB, as a robot
study's or a tuning point's. M points are run
  - serially in this process (the reference time per point t1),
  - as a sweep on a LocalCluster of 1 worker process, and of 2,
with the cluster started before the clock (its start-up is reported
apart). The three run --repeats times (3), in rounds of alternating order
(serial, 1, 2, then 2, 1, serial, ...), every sweep on fresh worker
processes; the times reported are the medians over the rounds, with their
spread (min, max, max / min) and each round's own 1 -> 2 ratio, so that one
process whose point happens to cost more (or less) does not decide the
ratio. Overhead per point = (T_sweep,1 - T_serial) / M, as a fraction of
t1 (target <= 5 %); speed-up = T_sweep,1 / T_sweep,2 (target >= 1.8 on 2
cores). The workers' CPU time over each sweep's wall time says how many
cores they got: on a machine shared with other work the speed-up is bounded
by it, not by the sweep. The CPU time per point is reported for the serial
points (each) and for each worker of each sweep (its CPU time over the
points it ran, from Dask's task stream): its spread is the
process-to-process variation of the same point. The same is measured for points whose summary is
large (--heavy: 200 samples and about 18,000 trials a point, a 3.9 MB
summary.json that the worker parses and the client writes), where moving
the summary is most of the overhead. --samples fixes the trials' length
instead of calibrating it (233,641: the committed runs' point). Writes
benchmarks/results/sweep_benchmark.json (or --out).

  PYTHONPATH=build/python OPENBLAS_NUM_THREADS=1 /usr/bin/python3 benchmarks/sweep_benchmark.py
"""

import argparse
import json
import os
import platform
import resource
import statistics
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import ilc  # noqa: E402
from ilc.sweep import _connect  # noqa: E402


def _cpu_seconds():
    """User + system CPU time of this (worker) process, s (getrusage: to
    the microsecond, where os.times counts clock ticks of 10 ms)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def config(reference, trials):
    return {
        "name": "nmp_benchmark",
        "plant": {"A": [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]], "B": [[1], [0], [0]],
                  "C": [[0.5, -0.9, 0.225]], "D": [[0]], "Ts": 0.01},
        "reference": reference, "reference_inputs": [], "correction_inputs": [0],
        "trials": trials,
        "law": {"type": "norm-optimal", "Q": 1, "R": 0, "S": 0.001, "backend": "riccati"},
    }


def write_reference(folder, samples):
    """A smooth 0 -> 1 step of `samples` samples at Ts = 0.01 s as CSV (t, y) in folder."""
    path = os.path.join(folder, f"reference_{samples}.csv")
    t = np.arange(samples) * 0.01
    s = np.clip((t - 0.5) / (t[-1] - 1.0), 0, 1)
    with open(path, "w") as f:
        f.write("t,y\n")
        for a, b in zip(t, 10 * s**3 - 15 * s**4 + 6 * s**5):
            f.write(f"{a!r},{b!r}\n")
    return path


def _spread(values):
    """median, min, max and max / min of a list of positive numbers."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "max_over_min": max(values) / min(values) if min(values) > 0 else None}


def run_point(command, base, key, value):
    """One point as the serial call the sweep stands for: `ilc.lti` of the
    base config with law.S = value, or `ilc.reproduce_paper` of the base
    options with gain = value."""
    if command == "lti":
        c = json.loads(json.dumps(base))
        c["law"]["S"] = value
        return ilc.lti(c)
    return ilc.reproduce_paper(**dict(base, **{key: value}))


def run_serial(command, base, key, values):
    """The points one after the other in this process: wall and CPU time,
    and the CPU time of each point."""
    per_point = []
    cpu_start = _cpu_seconds()
    start = time.perf_counter()
    for v in values:
        before = _cpu_seconds()
        run_point(command, base, key, v)
        per_point.append(_cpu_seconds() - before)
    return {"wall_s": time.perf_counter() - start, "cpu_s": _cpu_seconds() - cpu_start,
            "cpu_per_point_s": per_point, "load_average_1": os.getloadavg()[0]}


def _serial_in_child(args):
    command, base, key, values = args
    return run_serial(command, base, key, values)


def run_plain_processes(processes, command, base, key, values):
    """The machine's own scaling for these points, without Dask:
    `processes` fresh processes (started and warmed up before the clock)
    run the points serially, split evenly, at the same time. Wall time of
    the group; one process is the reference of the ceiling below (a fresh
    process, like a worker, not this long-lived one)."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    parts = [values[i::processes] for i in range(processes)]
    with context.Pool(processes) as pool:
        pool.map(_serial_in_child, [(command, base, key, [values[0]])] * processes)  # warm-up
        start = time.perf_counter()
        results = pool.map(_serial_in_child, [(command, base, key, p) for p in parts])
        elapsed = time.perf_counter() - start
    return {"wall_s": elapsed, "cpu_s": sum(r["cpu_s"] for r in results),
            "cpu_per_point_s": [c for r in results for c in r["cpu_per_point_s"]],
            "load_average_1": os.getloadavg()[0]}


def run_sweep(workers, spec, tiny):
    """One sweep of spec on a fresh LocalCluster of `workers` worker
    processes (started before the clock), and the sweep of 40 tiny points
    on the same cluster: times, the workers' CPU time, and each worker's
    CPU time per point it ran."""
    from distributed import get_task_stream

    start = time.perf_counter()
    client, cluster = _connect(workers, None)
    try:
        client.wait_for_workers(workers)
        # Import the package on the workers before the clock, as a long sweep would.
        client.run(lambda: __import__("ilc") and None)
        startup = time.perf_counter() - start
        start = time.perf_counter()
        ilc.sweep(tiny, client=client)
        tiny_per_point = (time.perf_counter() - start) / len(tiny["grid"]["law.S"])
        before = client.run(_cpu_seconds)
        load_before = os.getloadavg()[0]
        with get_task_stream(client) as stream:
            start = time.perf_counter()
            records = ilc.sweep(spec, client=client)
            elapsed = time.perf_counter() - start
        after = client.run(_cpu_seconds)
    finally:
        client.close()
        cluster.close()
    assert all("error" not in r for r in records)
    names = {w: f"worker {i}" for i, w in enumerate(sorted(after))}
    points = {w: 0 for w in after}
    compute = []
    for task in stream.data:
        if task.get("worker") in points:
            points[task["worker"]] += 1
        compute += [ss["stop"] - ss["start"] for ss in task.get("startstops", [])
                    if ss.get("action") == "compute"]
    cpu = {w: after[w] - before[w] for w in after if w in before}
    total = sum(cpu.values())
    run = {"startup_s": startup, "sweep_s": elapsed, "worker_cpu_s": total,
           "cores_obtained": total / elapsed, "load_average_1": load_before,
           "tiny_point_sweep_s_per_point": tiny_per_point,
           "points_per_worker": {names[w]: points[w] for w in cpu},
           # A worker's CPU time over the points it ran: the cost of a point
           # in that process (the sweep's own work included).
           "cpu_per_point_s": {names[w]: cpu[w] / points[w] for w in cpu if points[w] > 0},
           "task_compute_s": _spread(compute) if compute else None,
           "records": records}
    return run


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=12)
    parser.add_argument("--point-seconds", type=float, default=1.0)
    parser.add_argument("--samples", type=int, default=None,
                        help="samples per trial instead of the calibration to --point-seconds "
                        "(233641: the committed runs' point)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="rounds of (serial, 1 worker, 2 workers), in alternating order; "
                        "medians over the rounds are reported")
    parser.add_argument("--heavy", action="store_true",
                        help="points with a 3.9 MB summary (many short trials)")
    parser.add_argument("--robot", action="store_true",
                        help="points of the paper's serial ILC on the simulated robot "
                        "(reproduce-paper at 6.1 m, iterations calibrated to --point-seconds)")
    parser.add_argument("--out", default=None,
                        help="JSON output (default benchmarks/results/sweep_benchmark.json, "
                        "sweep_benchmark_heavy.json with --heavy)")
    args = parser.parse_args()
    if args.repeats < 1 or args.points < 1:
        parser.error("--repeats and --points must be at least 1")
    if args.out is None:
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                "sweep_benchmark_heavy.json" if args.heavy else
                                "sweep_benchmark_robot.json" if args.robot else
                                "sweep_benchmark.json")

    folder = tempfile.mkdtemp(prefix="ilc-sweep-benchmark-")
    command, key = "lti", "law.S"
    if args.robot:
        command, key = "reproduce-paper", "gain"
        start = time.perf_counter()
        ilc.reproduce_paper(iterations=1, heights=[6.1])
        per_trial = (time.perf_counter() - start) / 2  # iterations + 1 trials
        iterations = max(1, round(args.point_seconds / per_trial) - 1)
        base = {"iterations": iterations, "heights": [6.1]}
        trials, samples = iterations + 1, None
    elif args.heavy:
        # Calibrate the trial count of 200-sample trials to about point_seconds.
        reference = write_reference(folder, 200 if args.samples is None else args.samples)
        probe = 1000
        start = time.perf_counter()
        ilc.lti(config(reference, probe))
        per_trial = (time.perf_counter() - start) / probe
        trials = max(10, int(args.point_seconds / per_trial))
    else:
        # Calibrate the length of 20 trials to about point_seconds.
        trials = 20
        if args.samples is None:
            probe = 5000
            start = time.perf_counter()
            ilc.lti(config(write_reference(folder, probe), trials))
            per_sample = (time.perf_counter() - start) / probe
            reference = write_reference(folder, max(200, int(args.point_seconds / per_sample)))
        else:
            reference = write_reference(folder, args.samples)
    if not args.robot:
        base = config(reference, trials)
        samples = sum(1 for _ in open(reference)) - 1
        values = [1e-3 * (1 + 0.01 * i) for i in range(args.points)]
    else:
        values = [1.0 - 0.005 * i for i in range(args.points)]
    spec = {"command": command, "base": base, "grid": {key: values}}
    # The sweep's own cost per point, nearly free of the point's work: 40
    # runs of 2 trials (about 1 ms each) through the same path.
    tiny = {"command": "lti", "base": config(write_reference(folder, 200), 2),
            "grid": {"law.S": [1e-3 * (1 + 0.01 * i) for i in range(40)]}}

    # Rounds in alternating order (serial, 1, 2 / 2, 1, serial / ...), so
    # that a change of the machine's load shifts all three alike; each
    # sweep on fresh worker processes, so that the spread over rounds
    # includes the process-to-process variation of a point's cost.
    runs = {"serial": [], "1": [], "2": [], "one_process": [], "two_processes": []}
    for r in range(args.repeats):
        order = ("serial", 1, 2, "one_process", "two_processes") if r % 2 == 0 else \
            ("two_processes", "one_process", 2, 1, "serial")
        for what in order:
            if what == "serial":
                run = run_serial(command, base, key, values)
                runs["serial"].append(run)
                print(f"round {r}: serial {run['wall_s']:.2f} s (CPU {run['cpu_s']:.2f} s), "
                      f"load {run['load_average_1']:.1f}", file=sys.stderr)
            elif what in ("one_process", "two_processes"):
                run = run_plain_processes(1 if what == "one_process" else 2, command, base, key,
                                          values)
                runs[what].append(run)
                print(f"round {r}: {what.replace('_', ' ')} (plain) {run['wall_s']:.2f} s "
                      f"(CPU {run['cpu_s']:.2f} s), load {run['load_average_1']:.1f}",
                      file=sys.stderr)
            else:
                run = run_sweep(what, spec, tiny)
                records = run.pop("records")
                runs[str(what)].append(run)
                per_point = ", ".join(f"{k} {v:.3f} s" for k, v in run["cpu_per_point_s"].items())
                print(f"round {r}: {what} worker(s): cluster start {run['startup_s']:.2f} s, "
                      f"sweep {run['sweep_s']:.2f} s, worker CPU {run['worker_cpu_s']:.2f} s "
                      f"({run['cores_obtained']:.2f} cores; per point {per_point}), "
                      f"load {run['load_average_1']:.1f}", file=sys.stderr)

    def median(what, key):
        return statistics.median(run[key] for run in runs[what])

    serial = median("serial", "wall_s")
    t1 = serial / args.points
    sweep1, sweep2 = median("1", "sweep_s"), median("2", "sweep_s")
    tiny_per_point = median("1", "tiny_point_sweep_s_per_point")
    overhead = (sweep1 - serial) / args.points
    # Each round's 1 -> 2 worker ratio (the two sweeps of a round run next
    # to each other).
    per_round = [a["sweep_s"] / b["sweep_s"] for a, b in zip(runs["1"], runs["2"])]
    # The machine's own ceiling for these points: one fresh process running
    # them all against two running half each, side by side (no Dask), per
    # round.
    ceiling_per_round = [a["wall_s"] / b["wall_s"]
                         for a, b in zip(runs["one_process"], runs["two_processes"])]
    ceiling = statistics.median(ceiling_per_round)
    cpu_per_point = {
        "serial": [c for run in runs["serial"] for c in run["cpu_per_point_s"]],
        "1": [c for run in runs["1"] for c in run["cpu_per_point_s"].values()],
        "2": [c for run in runs["2"] for c in run["cpu_per_point_s"].values()],
        "one_process": [c for run in runs["one_process"] for c in run["cpu_per_point_s"]],
        "two_processes": [c for run in runs["two_processes"] for c in run["cpu_per_point_s"]],
    }
    summary = {
        "what": ("ilc.sweep of " + ("reproduce-paper runs (the paper's serial ILC on the "
                                    "simulated robot)" if args.robot else "LTI sandbox runs")
                 + " on a Dask LocalCluster (one thread per worker)"),
        "command": command,
        "machine": {"cpus": os.cpu_count(), "load_average_1_5_15": list(os.getloadavg()),
                    "python": platform.python_version()},
        "points": args.points,
        "trials_per_point": trials,
        "samples_per_trial": samples,
        "summary_bytes_per_point": len(json.dumps(records[0]["result"])),
        "repeats": args.repeats,
        # The keys of a single run, now medians over the rounds.
        "serial_s": serial,
        "serial_per_point_s": t1,
        "sweep_1_worker_s": sweep1,
        "sweep_2_workers_s": sweep2,
        "cluster_startup_s": {"1": median("1", "startup_s"), "2": median("2", "startup_s")},
        "worker_cpu_s": {"1": median("1", "worker_cpu_s"), "2": median("2", "worker_cpu_s")},
        # CPU time the workers got per second of the sweep: 2 on an idle
        # 2-core machine with 2 workers; less when other processes share it.
        "cores_obtained": {"1": median("1", "cores_obtained"),
                           "2": median("2", "cores_obtained")},
        "load_average_1_at_sweep": {"1": median("1", "load_average_1"),
                                    "2": median("2", "load_average_1")},
        "serial_cpu_s": median("serial", "cpu_s"),
        "overhead_per_point_s": overhead,
        # Wall time per point of a sweep of 40 points of about 1 ms: an upper
        # bound of the per-point cost of the sweep itself (scheduling, moving
        # the summary, the client's bookkeeping), less sensitive to the load.
        "tiny_point_sweep_s_per_point": tiny_per_point,
        "tiny_point_fraction_of_point": tiny_per_point / t1,
        "overhead_fraction_of_point": overhead / t1,
        # median 1-worker sweep over median 2-worker sweep
        "speedup_1_to_2_workers": sweep1 / sweep2,
        "speedup_1_to_2_workers_per_round": per_round,
        # Two fresh plain processes against one on the same points (no Dask): what
        # this machine gives for them, and the sweep's share of it.
        "two_process_speedup": ceiling,
        "two_process_speedup_per_round": ceiling_per_round,
        "sweep_speedup_over_two_process_speedup": (sweep1 / sweep2) / ceiling,
        # The spread over rounds of each configuration's time (median, min,
        # max, max / min) and of the CPU time of a point: serial, each
        # point; on the workers, each worker's CPU over the points it ran.
        "spread": {
            "serial_s": _spread([run["wall_s"] for run in runs["serial"]]),
            "sweep_1_worker_s": _spread([run["sweep_s"] for run in runs["1"]]),
            "sweep_2_workers_s": _spread([run["sweep_s"] for run in runs["2"]]),
            "speedup_1_to_2_workers": _spread(per_round),
            "two_process_speedup": _spread(ceiling_per_round),
        },
        "cpu_per_point_s": {k: _spread(v) for k, v in cpu_per_point.items() if v},
        "runs": runs,
        "targets": {"overhead_fraction_of_point_max": 0.05, "speedup_min": 1.8},
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    print(json.dumps({k: summary[k] for k in ("serial_per_point_s", "overhead_per_point_s",
                                              "overhead_fraction_of_point",
                                              "tiny_point_sweep_s_per_point",
                                              "cores_obtained",
                                              "speedup_1_to_2_workers",
                                              "speedup_1_to_2_workers_per_round",
                                              "two_process_speedup",
                                              "sweep_speedup_over_two_process_speedup",
                                              "cpu_per_point_s")}, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
