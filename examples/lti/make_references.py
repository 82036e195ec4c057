#!/usr/bin/python3
"""Writes the reference CSVs of the LTI sandbox examples (one column per
plant output, time column t in s): a smooth sin^2 move, at rest at both
ends, for each example's sample time and duration."""
import numpy as np


def bump(ts, duration, start, stop, height):
    t = np.arange(int(round(duration / ts))) * ts
    r = np.where((t > start) & (t < stop),
                 height * np.sin(np.pi * (t - start) / (stop - start)) ** 2, 0.0)
    return t, r


def write(path, t, columns):
    with open(path, "w") as f:
        f.write("t[s]," + ",".join(name for name, _ in columns) + "\n")
        for k in range(len(t)):
            f.write(repr(float(t[k])) + "," + ",".join(repr(float(c[k])) for _, c in columns) + "\n")


if __name__ == "__main__":
    t, r = bump(0.001, 1.5, 0.2, 1.2, 0.1)            # msd: 0.1 m move at 1 kHz
    write("msd_reference.csv", t, [("x[m]", r)])
    t, r = bump(0.01, 3.0, 0.3, 2.4, 1.0)             # non-minimum phase: 100 Hz
    write("nmp_reference.csv", t, [("y", r)])
    t, r1 = bump(0.01, 2.0, 0.2, 1.4, 1.0)            # 2x2 servo: 100 Hz
    _, r2 = bump(0.01, 2.0, 0.6, 1.8, -0.5)
    write("servo_reference.csv", t, [("y1", r1), ("y2", r2)])
