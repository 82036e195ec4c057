#!/usr/bin/env python3
"""Output error's independence of its numerical device, as a table.

For the KUKA KR300 axis 1 example (examples/identify/kuka_axis1.yaml, logs
in ../shared/data/kuka-kr300 beside the repository) and the simulated
robot's Joint 1 (examples/identify/joint1_two_mass.yaml, its log made here
by `ilc simulate`), runs `ilc identify` at shooting intervals 10, 100, 500
samples and continuity weights 1e2, 1e4, 1e6 and writes, for every free
parameter, the estimate, its covariance standard deviation and the spread
over 4 segments of the log, with the largest shift from the reference run
(K 100, w 1e2) in units of the reference's standard deviation.

Usage (from the repository's top folder, after building `ilc`):

    python3 benchmarks/identification_sweep.py --ilc build/apps/ilc \
        --out out/identification_sweep \
        --table benchmarks/results/identification_sweep.md

Each case is one `ilc identify` run: the whole sweep takes minutes, which
is why it is here and not in a test.
"""

import argparse
import json
import math
import pathlib
import re
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
INTERVALS = (10, 100, 500)
WEIGHTS = (1e2, 1e4, 1e6)


def with_estimator(text, interval, weight, base):
    """The example config with its log paths made absolute from `base` and
    the estimator's shooting_interval and continuity_weight set."""
    out = []
    for line in text.splitlines():
        m = re.match(r"^(\s*(estimation|validation):\s*)(\S+)(.*)$", line)
        if m and not m.group(3).startswith("{"):
            path = (base / m.group(3)).resolve()
            line = f"{m.group(1)}{path}{m.group(4)}"
        if re.match(r"^\s*(shooting_interval|continuity_weight|segments):", line):
            continue
        out.append(line)
        if re.match(r"^estimator:\s*$", line):
            out.append(f"  shooting_interval: {interval}")
            out.append(f"  continuity_weight: {weight:g}")
            out.append("  segments: 4")
    return "\n".join(out) + "\n"


def run_case(ilc, config, interval, weight, work):
    name = f"K{interval}_w{weight:g}"
    work.mkdir(parents=True, exist_ok=True)
    cfg = work / f"{name}.yaml"
    cfg.write_text(with_estimator(config.read_text(), interval, weight, config.parent))
    out = work / name
    t0 = time.perf_counter()
    r = subprocess.run([ilc, "identify", str(cfg), "--out", str(out), "--quiet"],
                       capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    pj = out / "parameters.json"
    if not pj.exists():
        sys.exit(f"{cfg}: ilc identify wrote no parameters.json (exit {r.returncode}):\n{r.stderr}")
    j = json.loads(pj.read_text())
    seg = j.get("solver", {}).get("output_error", {}).get("segments", {}).get("parameters", {})
    rows = {}
    for p, e in j["parameters"].items():
        if e["fixed"]:
            continue
        rows[p] = {"estimate": e["estimate"], "std": e["std"], "at_bound": e["at_bound"],
                   "segment_std": seg.get(p, {}).get("std")}
    return {"interval": interval, "weight": weight, "status": j.get("status"),
            "exit": r.returncode, "seconds": seconds, "parameters": rows,
            "cost": j.get("solver", {}).get("output_error", {}).get("final_cost")}


def fmt(x):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.4g}"


def table(title, cases):
    ref = next(c for c in cases if c["interval"] == 100 and c["weight"] == 1e2)
    names = list(ref["parameters"].keys())
    lines = [f"### {title}", "",
             "| K | w | status | " + " | ".join(names) + " | max shift / std | s |",
             "|---|---|---|" + "---|" * len(names) + "---|---|"]
    for c in cases:
        cells, worst = [], 0.0
        for p in names:
            e = c["parameters"].get(p)
            r = ref["parameters"][p]
            if e is None:
                cells.append("-")
                continue
            cells.append(f"{fmt(e['estimate'])} ± {fmt(e['std'])} (seg {fmt(e['segment_std'])})"
                         + (" at bound" if e["at_bound"] else ""))
            if r["std"] and r["std"] > 0:
                worst = max(worst, abs(e["estimate"] - r["estimate"]) / r["std"])
        lines.append(f"| {c['interval']} | {c['weight']:g} | {c['status']} | " + " | ".join(cells)
                     + f" | {worst:.2f} | {c['seconds']:.1f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ilc", default=str(ROOT / "build" / "apps" / "ilc"))
    ap.add_argument("--out", default=str(ROOT / "out" / "identification_sweep"))
    ap.add_argument("--table", default=str(ROOT / "benchmarks" / "results" / "identification_sweep.md"))
    ap.add_argument("--only", choices=("kuka", "joint1"), help="one example only")
    a = ap.parse_args()
    work = pathlib.Path(a.out)
    work.mkdir(parents=True, exist_ok=True)
    sections = ["# Output error against its numerical device", "",
                "Made by benchmarks/identification_sweep.py: each estimate ± its covariance "
                "standard deviation (seg: spread over 4 segments of the log) at shooting interval "
                "K (samples) and continuity weight w; the last columns give the largest shift "
                "of a free parameter from the K 100, w 1e2 run in units of that run's standard "
                "deviation (the required bound is 0.5) and the run's wall time.", ""]
    # With --only, the other example's rows are kept from the last run.
    previous = pathlib.Path(a.table).with_suffix(".json")
    results = json.loads(previous.read_text()) if a.only and previous.exists() else {}
    titles = {"kuka_axis1": "KUKA KR300 axis 1, log A (examples/identify/kuka_axis1.yaml)",
              "joint1_two_mass": "Simulated robot, Joint 1 (examples/identify/joint1_two_mass.yaml)"}
    examples = []
    if a.only in (None, "kuka"):
        examples.append(("KUKA KR300 axis 1, log A (examples/identify/kuka_axis1.yaml)",
                         ROOT / "examples" / "identify" / "kuka_axis1.yaml", None))
    if a.only in (None, "joint1"):
        examples.append(("Simulated robot, Joint 1 (examples/identify/joint1_two_mass.yaml)",
                         ROOT / "examples" / "identify" / "joint1_two_mass.yaml",
                         ["simulate", "--out", str(ROOT / "out" / "joint1"), "--excite", "1",
                          "--height", "1.6", "--extension", "-1.0", "--amplitude", "1e-3",
                          "--f-min", "3", "--f-max", "20", "--duration", "6", "--quiet"]))
    for title, config, make_log in examples:
        if make_log is not None:
            subprocess.run([a.ilc] + make_log, check=True, capture_output=True)
        cases = []
        for K in INTERVALS:
            for w in WEIGHTS:
                c = run_case(a.ilc, config, K, w, work / config.stem)
                print(f"{config.stem} K {K} w {w:g}: {c['status']} in {c['seconds']:.1f} s",
                      flush=True)
                cases.append(c)
        results[config.stem] = cases
    for stem, title in titles.items():
        if stem in results:
            sections.append(table(title, results[stem]))
    pathlib.Path(a.table).write_text("\n".join(sections))
    pathlib.Path(a.table).with_suffix(".json").write_text(json.dumps(results, indent=1) + "\n")
    print(f"wrote {a.table}")


if __name__ == "__main__":
    main()
