#!/usr/bin/env python3
"""CPU time of one sweep benchmark point, each run in a fresh process.

The point of benchmarks/sweep_benchmark.py (norm-optimal ILC, Riccati, on
the non-minimum-phase plant of examples/lti/nmp_norm_optimal.yaml, 20
trials) with a fixed reference length (--samples, 233,641 by default: the
length the benchmark calibrated to about 1 s on the idle machine) runs in
--processes separate Python processes, one after the other. Each reports
the user + system CPU time and the minor page faults of ilc.lti() alone
(getrusage of the process before and after, the package imported and the
reference written before). The spread of these over processes is the
process-to-process noise that a 1 -> 2 worker speed-up measured with one
sweep each inherits. Prints one JSON object; writes nothing else.

  PYTHONPATH=build/python OPENBLAS_NUM_THREADS=1 /usr/bin/python3 benchmarks/sweep_point_cpu.py
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

HERE = os.path.dirname(os.path.abspath(__file__))


def _child(reference, trials):
    sys.path.insert(0, HERE)
    import ilc
    from sweep_benchmark import config

    c = config(reference, trials)
    before = resource.getrusage(resource.RUSAGE_SELF)
    ilc.lti(c)
    after = resource.getrusage(resource.RUSAGE_SELF)
    print(json.dumps({
        "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "user_s": after.ru_utime - before.ru_utime,
        "sys_s": after.ru_stime - before.ru_stime,
        "minor_faults": after.ru_minflt - before.ru_minflt,
    }))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=233641)
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--processes", type=int, default=5)
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.child, args.trials)
        return
    sys.path.insert(0, HERE)
    from sweep_benchmark import write_reference

    folder = tempfile.mkdtemp(prefix="ilc-sweep-point-")
    reference = write_reference(folder, args.samples)
    runs = []
    for _ in range(args.processes):
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", reference,
                              "--trials", str(args.trials)],
                             check=True, capture_output=True, text=True).stdout
        runs.append(json.loads(out.strip().splitlines()[-1]))
        print(f"cpu {runs[-1]['cpu_s']:.3f} s (user {runs[-1]['user_s']:.3f}, "
              f"sys {runs[-1]['sys_s']:.3f}), {runs[-1]['minor_faults']} minor faults",
              file=sys.stderr)
    cpu = [r["cpu_s"] for r in runs]
    print(json.dumps({
        "samples": args.samples, "trials": args.trials,
        "load_average_1_5_15": list(os.getloadavg()),
        "cpu_s": cpu,
        "cpu_median_s": statistics.median(cpu),
        "cpu_min_s": min(cpu), "cpu_max_s": max(cpu),
        "cpu_spread_max_over_min": max(cpu) / min(cpu),
        "minor_faults": [r["minor_faults"] for r in runs],
        "user_s": [r["user_s"] for r in runs], "sys_s": [r["sys_s"] for r in runs],
    }, indent=1))


if __name__ == "__main__":
    main()
