#!/usr/bin/env python3
"""The residual of a KUKA validation fit against deflection and link velocity.

Reads what `ilc identify examples/identify/kuka_axis1.yaml --out DIR` writes
for a log (DIR/fit_<log>.csv: t, measured and predicted motor position on
the load side, rad) and the log itself (link encoder q_se_deg_1, degrees),
and gives the residual r = measured - model motor position, which with the
link encoder an input of the motor equation is also the residual of the
deflection q_mot - q_se. Prints the residual's RMS binned by the measured
deflection and by the link velocity (central differences of q_se) as the
tables of docs/identify.md, with the correlations of |r| against both,
and draws docs/images/kuka_residual.png with gnuplot: two panels, every
sample as a dot and the binned RMS as a line.

    python3 scripts/kuka_residual.py out/kuka_axis1/fit_rec_FF_B_08ms.csv \\
        ../shared/data/kuka-kr300/rec_FF_B_08ms.csv docs/images/kuka_residual.png

Python's standard library and gnuplot only.
"""

import csv
import math
import os
import subprocess
import sys
import tempfile

DEFLECTION_BINS = [(0.0, 0.5), (0.5, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, 3.0)]  # mrad
VELOCITY_BINS = [(-math.inf, -0.2), (-0.2, -0.05), (-0.05, 0.05), (0.05, 0.2), (0.2, math.inf)]  # rad/s


def read_columns(path, names):
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        index = []
        for name in names:
            matches = [i for i, h in enumerate(header) if h == name or h.startswith(name + "[")]
            if not matches:
                sys.exit(f"{path}: no column '{name}' (columns: {', '.join(header)})")
            index.append(matches[0])
        out = [[] for _ in names]
        for row in rows:
            for c, i in zip(out, index):
                c.append(float(row[i]))
    return out


def correlation(a, b):
    n = len(a)
    ma, mb = sum(a) / n, sum(b) / n
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    return sab / math.sqrt(saa * sbb)


def binned(x, r, bins):
    out = []
    for lo, hi in bins:
        sel = [ri for xi, ri in zip(x, r) if lo <= xi < hi]
        rms = math.sqrt(sum(v * v for v in sel) / len(sel)) if sel else float("nan")
        out.append((lo, hi, len(sel), rms))
    return out


def label(lo, hi):
    if lo == -math.inf:
        return f"< {hi:g}"
    if hi == math.inf:
        return f"> {lo:g}"
    return f"{lo:g}..{hi:g}"


def table(title, rows):
    print(f"| {title} | " + " | ".join(label(lo, hi) for lo, hi, _, _ in rows) + " |")
    print("|---|" + "---|" * len(rows))
    print("| samples | " + " | ".join(str(n) for _, _, n, _ in rows) + " |")
    print("| residual RMS (mrad) | " + " | ".join(f"{v:.2f}" for _, _, _, v in rows) + " |")


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    fit_csv, log_csv, png = sys.argv[1:]
    t, measured, model = read_columns(fit_csv, ["t", "measured_motor_position", "predicted_motor_position"])
    (q_se_deg,) = read_columns(log_csv, ["q_se_deg_1"])
    if len(q_se_deg) != len(t):
        sys.exit(f"{fit_csv} has {len(t)} samples, {log_csv} {len(q_se_deg)}: not the same log")
    deg = math.pi / 180.0
    q_se = [v * deg for v in q_se_deg]
    n = len(t)
    Ts = (t[-1] - t[0]) / (n - 1)
    velocity = [(q_se[min(k + 1, n - 1)] - q_se[max(k - 1, 0)]) / (Ts * (min(k + 1, n - 1) - max(k - 1, 0)))
                for k in range(n)]
    residual = [1e3 * (a - b) for a, b in zip(measured, model)]  # mrad
    deflection = [1e3 * (a - b) for a, b in zip(measured, q_se)]  # mrad
    mean = sum(deflection) / n
    print(f"{n} samples; deflection RMS about its mean {math.sqrt(sum((d - mean) ** 2 for d in deflection) / n):.3f} mrad, "
          f"residual RMS {math.sqrt(sum(r * r for r in residual) / n):.3f} mrad")
    absr = [abs(r) for r in residual]
    print(f"correlation of |residual| with the link velocity {correlation(absr, velocity):.2f}, "
          f"with the deflection {correlation(absr, deflection):.2f}; of the residual with them "
          f"{correlation(residual, velocity):.2f}, {correlation(residual, deflection):.2f}")
    by_deflection = binned(deflection, residual, DEFLECTION_BINS)
    by_velocity = binned(velocity, residual, VELOCITY_BINS)
    table("deflection (mrad)", by_deflection)
    print()
    table("link velocity (rad/s)", by_velocity)

    vmin, vmax = min(velocity), max(velocity)
    with tempfile.TemporaryDirectory() as tmp:
        samples = os.path.join(tmp, "samples.dat")
        with open(samples, "w") as f:
            for d, v, r in zip(deflection, velocity, residual):
                f.write(f"{d} {v} {r}\n")

        def steps(path, rows, lo_clip, hi_clip):
            # The binned RMS as a step line over each bin's range (the open
            # bins clipped to the data), drawn at +RMS and -RMS.
            with open(path, "w") as f:
                for lo, hi, count, rms in rows:
                    if count == 0:
                        continue
                    lo, hi = max(lo, lo_clip), min(hi, hi_clip)
                    f.write(f"{lo} {rms}\n{hi} {rms}\n")
                f.write("\n")

        bins_d = os.path.join(tmp, "bins_deflection.dat")
        bins_v = os.path.join(tmp, "bins_velocity.dat")
        steps(bins_d, by_deflection, min(deflection), max(deflection))
        steps(bins_v, by_velocity, vmin, vmax)
        script = f"""
set terminal pngcairo size 1200,480 font 'sans,11'
set output '{png}'
set multiplot layout 1,2 title 'log B fitted with the log A estimate: residual = measured - model deflection'
set grid
set ylabel 'residual (mrad)'
set key top left
set xlabel 'measured deflection q_{{mot}} - q_{{se}} (mrad)'
plot '{samples}' using 1:3 with points pt 7 ps 0.2 lc rgb '#7f7f7f' title 'samples', \\
     '{bins_d}' using 1:2 with lines lw 3 lc rgb '#d62728' title 'binned RMS', \\
     '{bins_d}' using 1:(-$2) with lines lw 3 lc rgb '#d62728' notitle
set xlabel 'link velocity (rad/s)'
plot '{samples}' using 2:3 with points pt 7 ps 0.2 lc rgb '#7f7f7f' title 'samples', \\
     '{bins_v}' using 1:2 with lines lw 3 lc rgb '#1f77b4' title 'binned RMS', \\
     '{bins_v}' using 1:(-$2) with lines lw 3 lc rgb '#1f77b4' notitle
unset multiplot
"""
        subprocess.run(["gnuplot"], input=script, text=True, check=True)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
