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
apart). Overhead per point = (T_sweep,1 - T_serial) / M, as a fraction of
t1 (target <= 5 %); speed-up = T_sweep,1 / T_sweep,2 (target >= 1.8 on 2
cores). The workers' CPU time over each sweep's wall time says how many
cores they got: on a machine shared with other work the speed-up is bounded
by it, not by the sweep. The same is measured for points whose summary is
large (--heavy: 200 samples and about 18,000 trials a point, a 3.9 MB
summary.json that the worker parses and the client writes), where moving
the summary is most of the overhead. Writes
benchmarks/results/sweep_benchmark.json.

  PYTHONPATH=build/python OPENBLAS_NUM_THREADS=1 /usr/bin/python3 benchmarks/sweep_benchmark.py
"""

import argparse
import json
import os
import platform
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import ilc  # noqa: E402
from ilc.sweep import _connect  # noqa: E402


def _cpu_seconds():
    """User + system CPU time of this (worker) process, s."""
    t = os.times()
    return t.user + t.system


def config(reference, trials):
    return {
        "name": "nmp_benchmark",
        "plant": {"A": [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]], "B": [[1], [0], [0]],
                  "C": [[0.5, -0.9, 0.225]], "D": [[0]], "Ts": 0.01},
        "reference": reference, "reference_inputs": [], "correction_inputs": [0],
        "trials": trials,
        "law": {"type": "norm-optimal", "Q": 1, "R": 0, "S": 0.001, "backend": "riccati"},
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=12)
    parser.add_argument("--point-seconds", type=float, default=1.0)
    parser.add_argument("--heavy", action="store_true",
                        help="points with a 3.9 MB summary (many short trials)")
    parser.add_argument("--out", default=None,
                        help="JSON output (default benchmarks/results/sweep_benchmark.json, "
                        "sweep_benchmark_heavy.json with --heavy)")
    args = parser.parse_args()
    if args.out is None:
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                "sweep_benchmark_heavy.json" if args.heavy else
                                "sweep_benchmark.json")

    folder = tempfile.mkdtemp(prefix="ilc-sweep-benchmark-")

    def write_reference(samples):
        path = os.path.join(folder, f"reference_{samples}.csv")
        t = np.arange(samples) * 0.01
        s = np.clip((t - 0.5) / (t[-1] - 1.0), 0, 1)
        with open(path, "w") as f:
            f.write("t,y\n")
            for a, b in zip(t, 10 * s**3 - 15 * s**4 + 6 * s**5):
                f.write(f"{a!r},{b!r}\n")
        return path

    if args.heavy:
        # Calibrate the trial count of 200-sample trials to about point_seconds.
        reference = write_reference(200)
        probe = 1000
        start = time.perf_counter()
        ilc.lti(config(reference, probe))
        per_trial = (time.perf_counter() - start) / probe
        trials = max(10, int(args.point_seconds / per_trial))
    else:
        # Calibrate the length of 20 trials to about point_seconds.
        trials = 20
        probe = 5000
        start = time.perf_counter()
        ilc.lti(config(write_reference(probe), trials))
        per_sample = (time.perf_counter() - start) / probe
        reference = write_reference(max(200, int(args.point_seconds / per_sample)))
    base = config(reference, trials)
    samples = sum(1 for _ in open(reference)) - 1
    values = [1e-3 * (1 + 0.01 * i) for i in range(args.points)]
    spec = {"command": "lti", "base": base, "grid": {"law.S": values}}

    cpu_start = _cpu_seconds()
    start = time.perf_counter()
    for v in values:
        c = json.loads(json.dumps(base))
        c["law"]["S"] = v
        ilc.lti(c)
    serial = time.perf_counter() - start
    serial_cpu = _cpu_seconds() - cpu_start
    t1 = serial / args.points

    results = {}
    for workers in (1, 2):
        start = time.perf_counter()
        client, cluster = _connect(workers, None)
        client.wait_for_workers(workers)
        # Import the package on the workers before the clock, as a long sweep would.
        client.run(lambda: __import__("ilc") and None)
        startup = time.perf_counter() - start
        if workers == 1:
            # The sweep's own cost per point, nearly free of the point's work:
            # 40 runs of 2 trials (about 1 ms each) through the same path.
            tiny = {"command": "lti", "base": config(write_reference(200), 2),
                    "grid": {"law.S": [1e-3 * (1 + 0.01 * i) for i in range(40)]}}
            start = time.perf_counter()
            ilc.sweep(tiny, client=client)
            tiny_per_point = (time.perf_counter() - start) / 40
        before = client.run(_cpu_seconds)
        load_before = os.getloadavg()[0]
        start = time.perf_counter()
        records = ilc.sweep(spec, client=client)
        elapsed = time.perf_counter() - start
        after = client.run(_cpu_seconds)
        cpu = sum(after[w] - before[w] for w in after if w in before)
        client.close()
        cluster.close()
        assert all("error" not in r for r in records)
        results[workers] = {"startup_s": startup, "sweep_s": elapsed, "worker_cpu_s": cpu,
                            "cores_obtained": cpu / elapsed, "load_average_1": load_before}
        print(f"{workers} worker(s): cluster start {startup:.2f} s, sweep {elapsed:.2f} s, "
              f"worker CPU {cpu:.2f} s ({cpu / elapsed:.2f} cores), load {load_before:.1f}",
              file=sys.stderr)

    overhead = (results[1]["sweep_s"] - serial) / args.points
    summary = {
        "what": "ilc.sweep of LTI sandbox runs on a Dask LocalCluster (one thread per worker)",
        "machine": {"cpus": os.cpu_count(), "load_average_1_5_15": list(os.getloadavg()),
                    "python": platform.python_version()},
        "points": args.points,
        "trials_per_point": trials,
        "samples_per_trial": samples,
        "summary_bytes_per_point": len(json.dumps(records[0]["result"])),
        "serial_s": serial,
        "serial_per_point_s": t1,
        "sweep_1_worker_s": results[1]["sweep_s"],
        "sweep_2_workers_s": results[2]["sweep_s"],
        "cluster_startup_s": {"1": results[1]["startup_s"], "2": results[2]["startup_s"]},
        "worker_cpu_s": {"1": results[1]["worker_cpu_s"], "2": results[2]["worker_cpu_s"]},
        # CPU time the workers got per second of the sweep: 2 on an idle
        # 2-core machine with 2 workers; less when other processes share it.
        "cores_obtained": {"1": results[1]["cores_obtained"], "2": results[2]["cores_obtained"]},
        "load_average_1_at_sweep": {"1": results[1]["load_average_1"],
                                    "2": results[2]["load_average_1"]},
        "serial_cpu_s": serial_cpu,
        "overhead_per_point_s": overhead,
        # Wall time per point of a sweep of 40 points of about 1 ms: an upper
        # bound of the per-point cost of the sweep itself (scheduling, moving
        # the summary, the client's bookkeeping), less sensitive to the load.
        "tiny_point_sweep_s_per_point": tiny_per_point,
        "tiny_point_fraction_of_point": tiny_per_point / t1,
        "overhead_fraction_of_point": overhead / t1,
        "speedup_1_to_2_workers": results[1]["sweep_s"] / results[2]["sweep_s"],
        "targets": {"overhead_fraction_of_point_max": 0.05, "speedup_min": 1.8},
    }
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    print(json.dumps({k: summary[k] for k in ("serial_per_point_s", "overhead_per_point_s",
                                              "overhead_fraction_of_point",
                                              "tiny_point_sweep_s_per_point",
                                              "cores_obtained",
                                              "speedup_1_to_2_workers")}, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
