"""The comparison of the learning laws on several plants, as one table.

    python3 scripts/compare_plants.py LABEL=DIR [LABEL=DIR ...] [--markdown FILE]

Each DIR is an `ilc compare` output folder (its summary.json). Prints, per
plant and height, the tip X RMS (mm, measured) of the paper's scheme,
norm-optimal and constrained norm-optimal ILC after iteration 1, 3 and the
last, ZV and ZVD shaping, and whether the comparison's claims hold:
norm-optimal reaches the paper's final RMS within 3 iterations and ends at
most at half of it.
"""
import json
import pathlib
import sys


def rms(method, j):
    its = method["iterations"]
    return its[min(j, len(its) - 1)]["tip_x_rms_mm"]


def rows(label, summary):
    claims = {}
    for t in summary["targets"]:
        claims.setdefault(t["height_m"], []).append(t)
    for h in summary["heights"]:
        m = h["methods"]
        last = len(m["paper"]["iterations"]) - 1
        reach = next((t for t in claims.get(h["height_m"], [])
                      if t["target"].startswith("norm-optimal reaches")), None)
        half = next((t for t in claims.get(h["height_m"], [])
                     if t["target"].startswith("norm-optimal final RMS")), None)
        yield {
            "plant": label, "height_m": h["height_m"], "last": last,
            "paper": (rms(m["paper"], 0), rms(m["paper"], 1), rms(m["paper"], last)),
            "norm_optimal": (rms(m["norm_optimal"], 1), rms(m["norm_optimal"], 3),
                             rms(m["norm_optimal"], last)),
            "constrained": rms(m["constrained"], last) if "constrained" in m else float("nan"),
            "zv": rms(m["zv"], 0) if "zv" in m else float("nan"),
            "zvd": rms(m["zvd"], 0) if "zvd" in m else float("nan"),
            "reaching": reach.get("first_iteration_reaching") if reach else None,
            "reach_met": reach["met"] if reach else None,
            "ratio": half.get("ratio") if half else None,
            "half_met": half["met"] if half else None,
        }


def main(argv):
    markdown = None
    plants = []
    args = iter(argv)
    for a in args:
        if a == "--markdown":
            markdown = next(args)
        elif "=" in a:
            label, folder = a.split("=", 1)
            plants.append((label, pathlib.Path(folder) / "summary.json"))
        else:
            sys.exit(f"compare_plants.py: expected LABEL=DIR or --markdown FILE, got '{a}'")
    if not plants:
        sys.exit(__doc__)
    header = ("| plant | height m | paper it. 0 / 1 / last | norm-optimal it. 1 / 3 / last | "
              "constrained last | ZV | ZVD | norm-optimal reaches paper's last at it. | "
              "norm-optimal last / paper's last |")
    lines = [header, "|" + "---|" * 9]
    for label, path in plants:
        if not path.exists():
            sys.exit(f"compare_plants.py: {path} does not exist (run `ilc compare` first)")
        for r in rows(label, json.loads(path.read_text())):
            p, n = r["paper"], r["norm_optimal"]
            reach = "-" if r["reaching"] is None else f"{r['reaching']} ({'met' if r['reach_met'] else 'MISSED'})"
            ratio = "-" if r["ratio"] is None else f"{r['ratio']:.3f} ({'met' if r['half_met'] else 'MISSED'})"
            lines.append(f"| {label} | {r['height_m']:.1f} | {p[0]:.3f} / {p[1]:.3f} / {p[2]:.3f} | "
                         f"{n[0]:.3f} / {n[1]:.3f} / {n[2]:.3f} | {r['constrained']:.3f} | "
                         f"{r['zv']:.3f} | {r['zvd']:.3f} | {reach} | {ratio} |")
    text = "\n".join(lines) + "\n"
    print("tip X RMS, mm (measured, 20 um tracker noise); last = iteration "
          f"{r['last']}; targets: reach within 3 iterations, ratio <= 0.5")
    print(text, end="")
    if markdown:
        pathlib.Path(markdown).write_text(text)


if __name__ == "__main__":
    main(sys.argv[1:])
