#!/usr/bin/env python3
"""Monte Carlo of the paper's serial ILC and of norm-optimal ILC over the
robot's uncertain parameters, on Dask (docs/python.md, "A worked example").

Every sample scales the robot parameter file's link inertias, the column
(torsion) and drive stiffnesses and the Coulomb friction of Joints 1 and 2
by independent factors U(0.9, 1.1) (+-10 %), then runs
  - the paper's scheme (`ilc reproduce-paper`, its design built from the
    sample's nominal model), and
  - norm-optimal ILC (`ilc compare --methods norm-optimal`, on a model
    identified from the sample's own simulated experiments),
at 6.1 m for --iterations learning iterations, with the same samples for
both. Writes, under --out (default out/monte_carlo):
  paper/, norm_optimal/   the two sweeps (points/*.json, table.csv,
                          sweep.png; resumed when run again)
  monte_carlo.png         tip X RMS against iteration (median, 5-95 %
                          band) and the distribution of the final RMS
  monte_carlo.json        those statistics

  PYTHONPATH=build/python /usr/bin/python3 examples/python/robot_monte_carlo.py \
      --samples 24 --iterations 10 --workers 2
"""

import argparse
import json
import os

import numpy as np

import ilc

# The uncertain parameters: dotted paths into data/robots/lcd_robot.yaml.
UNCERTAIN = (
    [f"robot.inertia.{link}.izz_kgm2" for link in ("link2", "link3", "link4", "hand")]
    + [f"robot.inertia.{link}.mass_kg" for link in ("link2", "link3", "link4")]
    + ["robot.torsion.k3_nm_per_rad", "robot.torsion.k4_nm_per_rad"]
    + [f"robot.drives.joint{j}.{k}" for j in (1, 2) for k in ("kr1_nm_per_rad", "kr2")]
    + [f"robot.drives.joint{j}.{k}" for j in (1, 2) for k in ("fmc_nm", "flc")]
)


def specs(samples, iterations, seed):
    distributions = {path: {"scale": [0.9, 1.1]} for path in UNCERTAIN}
    paper = {"command": "reproduce-paper", "base": {"iterations": iterations, "heights": [6.1]},
             "samples": samples, "seed": seed, "distributions": distributions,
             "columns": {"tip_rms_first_mm": "iterations[0].tip_x_rms_mm",
                         "tip_rms_last_mm": f"iterations[{iterations}].tip_x_rms_mm"}}
    norm = {"command": "compare",
            "base": {"iterations": iterations, "heights": [6.1], "methods": ["norm-optimal"]},
            "samples": samples, "seed": seed, "distributions": distributions,
            "columns": {
                "tip_rms_first_mm": "heights[0].methods.norm_optimal.iterations[0].tip_x_rms_mm",
                "tip_rms_last_mm":
                    f"heights[0].methods.norm_optimal.iterations[{iterations}].tip_x_rms_mm"}}
    return paper, norm


def curves(records, path):
    """Tip X RMS (mm) per iteration, one row per successful sample."""
    rows = []
    for r in records:
        if r["result"] is None:
            continue
        node = r["result"]
        for key in path:
            node = node[key]
        rows.append([it["tip_x_rms_mm"] for it in node])
    return np.array(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--scheduler", default=None)
    parser.add_argument("--out", default="out/monte_carlo")
    args = parser.parse_args()

    paper_spec, norm_spec = specs(args.samples, args.iterations, args.seed)
    paper = ilc.sweep(paper_spec, workers=args.workers, scheduler=args.scheduler,
                      out=os.path.join(args.out, "paper"))
    norm = ilc.sweep(norm_spec, workers=args.workers, scheduler=args.scheduler,
                     out=os.path.join(args.out, "norm_optimal"))
    laws = {
        "paper": curves(paper, ["iterations"]),
        "norm_optimal": curves(norm, ["heights", 0, "methods", "norm_optimal", "iterations"]),
    }
    stats = {"samples": args.samples, "iterations": args.iterations,
             "uncertain_parameters": UNCERTAIN, "scale": [0.9, 1.1],
             "failed": {"paper": sum(r["result"] is None for r in paper),
                        "norm_optimal": sum(r["result"] is None for r in norm)}}
    for name, c in laws.items():
        stats[name] = {
            "median_tip_rms_mm": np.median(c, axis=0).tolist(),
            "p05_tip_rms_mm": np.percentile(c, 5, axis=0).tolist(),
            "p95_tip_rms_mm": np.percentile(c, 95, axis=0).tolist(),
            "final_tip_rms_mm": {"min": float(c[:, -1].min()), "median": float(np.median(c[:, -1])),
                                 "max": float(c[:, -1].max())},
            "monotone_samples": int(np.sum(np.all(np.diff(c, axis=1) <= 0, axis=1))),
        }
    with open(os.path.join(args.out, "monte_carlo.json"), "w") as f:
        json.dump(stats, f, indent=1)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    finals = np.concatenate([c[:, -1] for c in laws.values()])
    bins = np.geomspace(finals.min() / 1.2, finals.max() * 1.2, 60)
    colours = {"paper": "tab:blue", "norm_optimal": "tab:red"}
    labels = {"paper": "paper's serial ILC", "norm_optimal": "norm-optimal ILC"}
    for name, c in laws.items():
        k = np.arange(c.shape[1])
        left.fill_between(k, np.percentile(c, 5, axis=0), np.percentile(c, 95, axis=0),
                          color=colours[name], alpha=0.25)
        left.plot(k, np.median(c, axis=0), color=colours[name],
                  label=f"{labels[name]} (median, 5-95 %)")
        right.hist(c[:, -1], bins=bins, color=colours[name], alpha=0.7, label=labels[name])
    left.set_yscale("log")
    left.set_xlabel("iteration")
    left.set_ylabel("tip X RMS, mm")
    left.grid(True, which="both", alpha=0.3)
    left.legend()
    right.set_xscale("log")
    right.set_xlabel(f"tip X RMS after iteration {args.iterations}, mm")
    right.set_ylabel("samples")
    right.legend()
    fig.suptitle(f"{args.samples} robots, inertias, stiffnesses and friction x U(0.9, 1.1), 6.1 m")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "monte_carlo.png"), dpi=100)
    print(json.dumps({name: stats[name]["final_tip_rms_mm"] for name in laws}, indent=1))
    print(f"wrote {os.path.join(args.out, 'monte_carlo.png')}, "
          f"{os.path.join(args.out, 'monte_carlo.json')}")


if __name__ == "__main__":
    main()
