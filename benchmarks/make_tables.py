#!/usr/bin/env python3
"""Turns lifted_benchmark JSON into the README tables.

    benchmarks/make_tables.py RUN.json [RUN2.json ...] [--readme benchmarks/README.md]

The first file is the main run; further files are repeat runs whose target
numbers are shown beside it. Without --readme the tables go to stdout; with
it they replace the part of the README between the lines
"<!-- tables:begin -->" and "<!-- tables:end -->" (written atomically).

Standard library only.
"""

import argparse
import json
import math
import os
import re
import statistics
import sys
import tempfile


NAME = re.compile(
    r"NormOptimal/(?P<kind>\w+)/(?P<backend>[\w-]+)/N:(?P<N>\d+)/n:(?P<n>\d+)/m:(?P<m>\d+)/ltv:(?P<ltv>\d)"
)
TO_SECONDS = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
TARGET = (10000, 20, 2, 0)  # N, n, m, ltv of the targets
BEGIN, END = "<!-- tables:begin -->", "<!-- tables:end -->"
STREAM = re.compile(r"Reference/StreamRead/bytes:(?P<bytes>\d+)$")


def load(path):
    """{(kind, backend, N, n, m, ltv): record} with time in seconds (median over repetitions)."""
    with open(path) as f:
        data = json.load(f)
    runs = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        stream = STREAM.match(b["name"])
        if stream and "bytes_per_second" in b:
            # Read bandwidth reference: key ("StreamRead", "reference", bytes, 0, 0, 0).
            key = ("StreamRead", "reference", int(stream["bytes"]), 0, 0, 0)
            runs.setdefault(key, []).append(
                {"error": False, "seconds": b["real_time"] * TO_SECONDS[b["time_unit"]],
                 "cpu": b["cpu_time"] * TO_SECONDS[b["time_unit"]],
                 "bytes_per_second": b["bytes_per_second"]})
            continue
        match = NAME.match(b["name"])
        if not match:
            continue
        g = match.groupdict()
        key = (g["kind"], g["backend"], int(g["N"]), int(g["n"]), int(g["m"]), int(g["ltv"]))
        record = dict(b)
        record["error"] = b.get("error_occurred", False)
        record["seconds"] = b["real_time"] * TO_SECONDS[b["time_unit"]]
        # CPU time of the measured call: the cpu_s counter for Setup (manual
        # wall time there), Google Benchmark's CPU time otherwise.
        record["cpu"] = b["cpu_s"] if "cpu_s" in b else b["cpu_time"] * TO_SECONDS[b["time_unit"]]
        runs.setdefault(key, []).append(record)
    out = {}
    for key, records in runs.items():
        best = dict(records[0])
        best["seconds"] = statistics.median(r["seconds"] for r in records)
        best["cpu"] = statistics.median(r["cpu"] for r in records)
        if "bytes_per_second" in best:
            best["bytes_per_second"] = statistics.median(r["bytes_per_second"] for r in records)
        out[key] = best
    return data["context"], out


def ms(seconds):
    return f"{seconds * 1e3:.3g}" if seconds is not None else "-"


def us(seconds):
    return f"{seconds * 1e6:.3g}" if seconds is not None else "-"


def mib(record):
    b = record.get("bytes")
    return f"{b / 2**20:.3g}" if b is not None else "-"


def context_table(context, path):
    keys = [
        ("date", "date"),
        ("cpu_model", "CPU"),
        ("num_cpus", "logical CPUs"),
        ("cpu_affinity", "CPUs the run was allowed (taskset)"),
        ("mhz_per_cpu", "MHz"),
        ("load_avg", "load average at start (1, 5, 15 min)"),
        ("uptime_before", "uptime before the run"),
        ("uptime_after", "uptime after the run"),
        ("cpu_avx2_fma", "AVX2/FMA (the Riccati stage kernels use them if yes)"),
        ("library_build_type", "Google Benchmark build"),
        ("blas_mapped", "BLAS/LAPACK libraries mapped"),
        ("blas_dgemm_from", "dgemm_ (level-3 BLAS) bound to"),
        ("lapack_dpotrf_from", "dpotrf_ (LAPACK) bound to"),
        ("blas_config", "OpenBLAS configuration"),
        ("blas_threads", "BLAS threads"),
        ("omp_threads", "OpenMP threads"),
        ("eigen", "Eigen"),
        ("heap_counting", "memory"),
    ]
    lines = [f"Run `{os.path.basename(path)}`:", "", "| | |", "|---|---|"]
    for key, label in keys:
        if key in context:
            value = context[key]
            if isinstance(value, list):
                value = ", ".join(f"{v:.2f}" for v in value)
            lines.append(f"| {label} | {value} |")
    return lines


def get(runs, kind, backend, N, n, m, ltv):
    r = runs.get((kind, backend, N, n, m, ltv))
    return None if r is None or r["error"] else r


def dense_extrapolation(runs, N_target, n, m, ltv):
    """Largest dense N measured, its setup and trial times, and the cubic / quadratic extrapolation."""
    measured = sorted(
        key[2] for key in runs if key[0] == "Setup" and key[1] == "dense-reference"
        and key[3:] == (n, m, ltv) and not runs[key]["error"]
    )
    if not measured:
        return None
    N = measured[-1]
    setup = runs[("Setup", "dense-reference", N, n, m, ltv)]["seconds"]
    trial_rec = get(runs, "Trial", "dense-reference", N, n, m, ltv)
    trial = trial_rec["seconds"] if trial_rec else None
    exponent = None
    if len(measured) >= 2:
        N0 = measured[-2]
        s0 = runs[("Setup", "dense-reference", N0, n, m, ltv)]["seconds"]
        exponent = math.log(setup / s0) / math.log(N / N0)
    scale = N_target / N
    return {
        "N": N,
        "setup": setup,
        "trial": trial,
        "exponent": exponent,
        "setup_extrapolated": setup * scale**3,
        "trial_extrapolated": trial * scale**2 if trial else None,
    }


def verdict(value, limit):
    if value is None:
        return "not measured"
    if value <= limit:
        return "met"
    return f"missed by {value / limit:.3g}x"


def target_rows(runs):
    """label -> (wall seconds, CPU seconds, limit or None)."""
    N, n, m, ltv = TARGET
    rows = {}

    def times(*records):
        if not all(records):
            return None, None
        return sum(r["seconds"] for r in records), sum(r["cpu"] for r in records)

    for backend in ("riccati", "cholmod"):
        s = get(runs, "Setup", backend, N, n, m, ltv)
        t = get(runs, "Trial", backend, N, n, m, ltv)
        rows[f"{backend} setup (<= 30 ms)"] = (*times(s), 30e-3)
        rows[f"{backend} trial (<= 3 ms)"] = (*times(t), 3e-3)
        ls = get(runs, "Setup", backend, N, n, m, 1)
        lt = get(runs, "Trial", backend, N, n, m, 1)
        ricc = backend == "riccati"
        rows[f"{backend} LTV setup" + (" (<= 18 ms)" if ricc else "")] = (
            *times(ls), 18e-3 if ricc else None)
        rows[f"{backend} LTV trial" + (" (<= 2 ms)" if ricc else "")] = (
            *times(lt), 2e-3 if ricc else None)
    s = get(runs, "Setup", "naive-sweep", N, n, m, 1)
    t = get(runs, "Trial", "naive-sweep", N, n, m, 1)
    rows["naive fixed-size LTV sweep setup (reference)"] = (*times(s), None)
    rows["naive fixed-size LTV sweep trial (reference)"] = (*times(t), None)
    for bounds in ("box", "rate"):
        s = get(runs, "Setup", f"ipopt-{bounds}", N, n, m, ltv)
        t = get(runs, "Trial", f"ipopt-{bounds}", N, n, m, ltv)
        label = f"ipopt {bounds}: setup + cold trial" + (" (<= 2 s)" if bounds == "box" else "")
        rows[label] = (*times(s, t), 2.0 if bounds == "box" else None)
        w = get(runs, "WarmTrial", f"ipopt-{bounds}", N, n, m, ltv)
        rows[f"ipopt {bounds}: warm-started trial"] = (*times(w), None)
    for bounds in ("box", "rate"):
        s = get(runs, "Setup", f"ipm-{bounds}", N, n, m, ltv)
        t = get(runs, "Trial", f"ipm-{bounds}", N, n, m, ltv)
        label = f"ipm {bounds}: setup + cold trial" + (" (<= 0.4 s)" if bounds == "box" else "")
        rows[label] = (*times(s, t), 0.4 if bounds == "box" else None)
        w = get(runs, "WarmTrial", f"ipm-{bounds}", N, n, m, ltv)
        rows[f"ipm {bounds}: warm-started trial"] = (*times(w), None)
    return rows


def cpu_ratio_lines(runs_list, paths):
    """Ipopt's CPU over the interior-point method's, setup + cold trial, same run."""
    N, n, m, ltv = TARGET
    lines = []
    for runs, path in zip(runs_list, paths):
        for bounds in ("box", "rate"):
            recs = [get(runs, k, f"{b}-{bounds}", N, n, m, ltv)
                    for b in ("ipopt", "ipm") for k in ("Setup", "Trial")]
            if not all(recs):
                continue
            ipopt = recs[0]["cpu"] + recs[1]["cpu"]
            ipm = recs[2]["cpu"] + recs[3]["cpu"]
            target = " (target >= 10x: " + ("met" if ipopt / ipm >= 10 else "missed") + ")" \
                if bounds == "box" else ""
            lines.append(
                f"- {os.path.basename(path)}, {bounds} bounds: Ipopt {ms(ipopt)} ms of CPU, "
                f"interior point {ms(ipm)} ms: **{ipopt / ipm:.3g}x** less CPU{target}.")
    return lines


def bandwidth_lines(runs_list, paths):
    """The LTV trial against the read bandwidth of the same run (Reference/StreamRead, 64 MiB)."""
    N, n, m, _ = TARGET
    p = m
    # Bytes the two sweeps read: one closed-loop block per stage,
    # (n + p + m) x (n + m), its columns padded to whole 64-byte lines, and
    # L (m x m), the stage padded to whole lines; read backward and forward.
    ldm = (n + p + m + 7) // 8 * 8
    packed = 2 * N * ((ldm * (n + m) + m * m + 7) // 8 * 8) * 8
    floor = 2 * N * n * n * 8  # any two-sweep layout reads an n x n block per stage twice
    lines = []
    for runs, path in zip(runs_list, paths):
        stream = runs.get(("StreamRead", "reference", 64 << 20, 0, 0, 0))
        trial = get(runs, "Trial", "riccati", N, n, m, 1)
        if not stream or not trial:
            continue
        bw = stream["bytes_per_second"]
        bound = packed / bw
        lines.append(
            f"- {os.path.basename(path)}, LTV trial against the read bandwidth: a 64 MiB sum "
            f"(Reference/StreamRead) reads {bw / 1e9:.3g} GB/s; the trial's two sweeps read "
            f"{packed / 1e6:.3g} MB of closed-loop stage blocks (2 N (ldm (n + m) + m^2) x 8 B, ldm = n + p + m in whole lines), "
            f"so at least {ms(bound)} ms at that bandwidth; measured {ms(trial['cpu'])} ms of CPU "
            f"({bound / trial['cpu'] * 100:.0f} % of the bandwidth's speed; above 100 % where "
            f"the caches still hold the end of one sweep when the next begins). The 2 ms target needs "
            f"{packed / 2e-3 / 1e9:.3g} GB/s for this layout, and even the floor of any layout "
            f"that reads the n x n transition block once per sweep ({floor / 1e6:.3g} MB) takes "
            f"{ms(floor / bw)} ms here.")
    return lines


def pair(wall, cpu):
    return "-" if wall is None else f"{ms(wall)} / {ms(cpu)}"


def targets_table(runs_list, paths):
    N, n, m, ltv = TARGET
    lines = [
        f"N = {N}, n = {n}, m = {m}, LTI unless marked. Wall / CPU time in ms, one column per run; "
        "the verdict uses the worst wall time of the runs, and in brackets the CPU time "
        "(what the code costs when it has a core to itself).",
        "",
        "| quantity | " + " | ".join(os.path.basename(p) for p in paths) + " | target |",
        "|---|" + "---|" * len(paths) + "---|",
    ]
    per_run = [target_rows(r) for r in runs_list]
    for label in per_run[0]:
        walls = [pr[label][0] for pr in per_run]
        cpus = [pr[label][1] for pr in per_run]
        limit = per_run[0][label][2]
        status = ""
        if limit:
            worst_wall = max((v for v in walls if v is not None), default=None)
            worst_cpu = max((v for v in cpus if v is not None), default=None)
            status = f"{verdict(worst_wall, limit)} (CPU: {verdict(worst_cpu, limit)})"
        lines.append(
            f"| {label} | " + " | ".join(pair(w, c) for w, c in zip(walls, cpus)) + f" | {status} |")
    ratio = cpu_ratio_lines(runs_list, paths)
    if ratio:
        lines += [""] + ratio
    bandwidth = bandwidth_lines(runs_list, paths)
    if bandwidth:
        lines += [""] + bandwidth
    # Speed-up against the dense lifted solve, extrapolated from its largest N.
    for runs, path in zip(runs_list, paths):
        d = dense_extrapolation(runs, N, n, m, ltv)
        s = get(runs, "Setup", "riccati", N, n, m, ltv)
        t = get(runs, "Trial", "riccati", N, n, m, ltv)
        if not (d and s and t and d["trial"]):
            continue
        dense_total = d["setup_extrapolated"] + d["trial_extrapolated"]
        ours = s["seconds"] + t["seconds"]
        exponent = f"{d['exponent']:.2f}" if d["exponent"] is not None else "n/a"
        lines += [
            "",
            f"Dense lifted solve ({os.path.basename(path)}, wall time): measured up to N = {d['N']} "
            f"(N m = {d['N'] * m}, the largest the benchmark builds): setup {ms(d['setup'])} ms, trial "
            f"{ms(d['trial'])} ms; its setup grows as N^{exponent} between the two largest N. "
            f"Extrapolated to N = {N} with N^3 (setup: G^T Q G and its Cholesky factor) and N^2 "
            f"(trial: a product and two triangular solves): setup {d['setup_extrapolated']:.3g} s, "
            f"trial {ms(d['trial_extrapolated'])} ms (not measured: G alone would take "
            f"{(N * m) ** 2 * 8 / 2**30:.1f} GiB per copy).",
            f"Riccati setup + trial = {ms(ours)} ms: **{dense_total / ours:.3g}x** faster than the "
            f"dense setup + trial (target >= 1000x: "
            f"{'met' if dense_total / ours >= 1000 else 'missed'}); trial alone "
            f"{d['trial_extrapolated'] / t['seconds']:.3g}x.",
        ]
    return lines


def family(runs, kinds_backends):
    """Groups (kind, backend, n, m, ltv) -> {N: record}."""
    groups = {}
    for key, r in runs.items():
        kind, backend, N, n, m, ltv = key
        if (kind, backend) not in kinds_backends:
            continue
        groups.setdefault((kind, backend, n, m, ltv), {})[N] = r
    return groups


def scaling_table(runs, field, label):
    """Per-sample time (wall and CPU) or bytes against N, with the spread over N = 1e3..1e5."""
    pairs = sorted({(k[0], k[1]) for k in runs})
    groups = family(runs, pairs)
    Ns = (1000, 10000, 100000)
    lines = [
        "| case | n | m | LTV | " + " | ".join(f"N = {N:g}" for N in Ns) + " | spread |",
        "|---|---|---|---|" + "---|" * len(Ns) + "---|",
    ]

    def spread_time(values):
        mean = sum(values) / len(values)
        dev = max(abs(v / mean - 1) for v in values)
        return f"+-{dev * 100:.0f} %" + ("" if dev <= 0.25 else " (over 25 %)")

    for (kind, backend, n, m, ltv), by_N in sorted(groups.items()):
        present = [N for N in Ns if N in by_N and not by_N[N]["error"]]
        if len(present) < 2:
            continue
        cells, walls, cpus, sizes = [], [], [], []
        for N in Ns:
            r = by_N.get(N)
            if r is None:
                cells.append("not run")
            elif r["error"]:
                cells.append("failed")
            elif field == "time":
                walls.append(r["seconds"] / N)
                cpus.append(r["cpu"] / N)
                cells.append(f"{us(walls[-1])} / {us(cpus[-1])}")
            else:
                sizes.append(r.get("bytes", 0) / N)
                cells.append(f"{sizes[-1]:.4g}")
        if field == "time":
            spread = f"wall {spread_time(walls)}, CPU {spread_time(cpus)}"
            if kind == "Setup" and backend == "riccati" and not ltv:
                spread += "; LTI setup is O(1) in N (stationary gain)"
        else:
            spread = f"{max(sizes) / min(sizes):.2f}x (max/min)" if min(sizes) > 0 else ""
        lines.append(
            f"| {kind} {backend} | {n} | {m} | {'yes' if ltv else 'no'} | " + " | ".join(cells)
            + f" | {spread} |")
    return [label, ""] + lines


def full_table(runs):
    lines = [
        "| case | N | n | m | LTV | wall [ms] | CPU [ms] | wall per sample [us] | heap peak [MiB] "
        "| notes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {"Setup": 0, "Trial": 1, "WarmTrial": 2}
    for key in sorted(runs, key=lambda k: (k[1], order.get(k[0], 9), k[5], k[2], k[3], k[4])):
        kind, backend, N, n, m, ltv = key
        r = runs[key]
        notes = []
        if r["error"]:
            notes.append("error: " + r.get("error_message", "")[:80])
        if "riccati_stages" in r:
            notes.append(f"{r['riccati_stages']:.0f} Riccati stages")
        if "factor_nnz" in r:
            notes.append(f"nnz(L) {r['factor_nnz']:.3g}")
        if "grad_residual" in r:
            notes.append(f"residual {r['grad_residual']:.1e}")
        if "allocs_per_trial" in r:
            notes.append(f"{r['allocs_per_trial']:.3g} allocations")
        if "ipopt_iterations" in r:
            notes.append(f"{r['ipopt_iterations']:.3g} Ipopt iterations")
        if "iterations" in r and backend.startswith("ipm"):
            notes.append(f"{r['iterations']:.3g} interior-point iterations")
        if "active_fraction" in r:
            notes.append(f"{r['active_fraction'] * 100:.0f} % active")
        lines.append(
            f"| {kind} {backend} | {N} | {n} | {m} | {'yes' if ltv else 'no'} | {ms(r['seconds'])} "
            f"| {ms(r['cpu'])} "
            f"| {us(r['seconds'] / N)} | {mib(r)} | {'; '.join(notes)} |"
        )
    return lines


def render(paths):
    loaded = [load(p) for p in paths]
    contexts = [c for c, _ in loaded]
    runs_list = [r for _, r in loaded]
    lines = ["### Conditions", ""]
    for context, path in zip(contexts, paths):
        lines += context_table(context, path) + [""]
    lines += ["### Targets", ""] + targets_table(runs_list, paths) + [""]
    lines += ["### Time per sample against N", ""]
    lines += scaling_table(
        runs_list[0], "time", "Microseconds per sample, wall / CPU; spread = largest deviation "
        "from the mean over the N measured (target +-25 %).") + [""]
    lines += ["### Memory against N", ""]
    lines += scaling_table(
        runs_list[0], "bytes", "Peak heap bytes per sample (linear memory = constant across N).")
    lines += [""]
    lines += ["### All cases", ""] + full_table(runs_list[0]) + [""]
    return "\n".join(lines)


def replace_section(readme, text):
    with open(readme) as f:
        content = f.read()
    if BEGIN not in content or END not in content:
        sys.exit(f"{readme}: needs the lines {BEGIN} and {END}")
    head, rest = content.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = head + BEGIN + "\n" + text + "\n" + END + tail
    directory = os.path.dirname(os.path.abspath(readme))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".README.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(new)
    os.replace(tmp, readme)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="Google Benchmark JSON of lifted_benchmark")
    parser.add_argument("--readme", help="README whose tables section is replaced")
    args = parser.parse_args()
    text = render(args.runs)
    if args.readme:
        replace_section(args.readme, text)
    else:
        print(text)


if __name__ == "__main__":
    main()
