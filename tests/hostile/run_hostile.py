#!/usr/bin/env python3
"""Hostile-input run of every `ilc` command (not part of CTest).

Throws malformed, truncated, fuzzed (mutated seed files), oversized and
aliasing inputs at `ilc lti`, `identify`, `simulate`, `update`, `filter`,
`reproduce-paper` (--iterations 1), `compare` (one iteration, one method)
and `sweep` (bad specifications), and classifies each outcome:

  ok           exit 0 (the input was valid after all)
  clear        exit 1, 2 or 3 with a message on stderr that names a file,
               line, key or option, under 300 characters, without an
               internal name (`::`, `Options`, `std::`, `basic_string`,
               a staging folder)
  unclear      exit 1, 2 or 3 otherwise
  crash        a signal or an exit code not in docs/exit-codes.md
  hang         no exit within the timeout (30 s)
  overwritten  an input file changed (SHA-256 of every input before and after)
  mixed        the --out folder, which held a marker file before the run,
               is neither entirely the old one (failed run) nor entirely
               new (successful run, or a failed computation, exit 2, which
               writes the outputs recording the failure)

Usage: python3 tests/hostile/run_hostile.py [--ilc build/apps/ilc]
           [--results tests/hostile/results.md] [--seed 1] [--jobs 2]
The counts go to the results file, with every unclear message.
"""
import argparse
import concurrent.futures as cf
import hashlib
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 30
INTERNAL = re.compile(r"::|Options\b|std::|basic_string|\.staging-|what\(\)|LiftedSystem|"
                      r"NormOptimalIlc|PlantInverse|SosFilter|LogReadOptions")


def sha(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


def tree_digest(folder):
    """{relative path: sha256} of every file in folder (symlinks as links)."""
    out = {}
    for dirpath, _, files in os.walk(folder):
        for name in files:
            p = Path(dirpath) / name
            rel = str(p.relative_to(folder))
            out[rel] = ("link:" + os.readlink(p)) if p.is_symlink() else sha(p)
    return out


# --------------------------------------------------------------------------
# Seeds: one folder per case, holding the inputs the command reads.

LTI_PLANT = """name: hostile
plant:
  A: [[1.8, -1.14, 0.272], [1, 0, 0], [0, 1, 0]]
  B: [[1], [0], [0]]
  C: [[0.5, -0.9, 0.225]]
  D: [[0]]
  Ts: 0.01
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 5
law:
  type: norm-optimal
  Q: 1
  R: 0
  S: 0.001
  backend: riccati
"""

LTI_PD = """plant:
  A: [[0.9, 0.05], [0, 0.8]]
  B: [[0.5, 0], [0.1, 0.4]]
  C: [[1, 0], [0, 1]]
  Ts: 0.01
reference: ref2.csv
reference_inputs: [0, 1]
correction_inputs: [0, 1]
trials: 4
law:
  type: pd
  kp: [[0.1125, -0.0625], [-0.05, 0.25]]
  kd: [[0.8875, 0.0625], [-0.2, 1.0]]
  preview: 1
"""

LTI_INVERSE = """plant: {A: [[0.9, 0.1], [0, 0.7]], B: [[0], [1]], C: [[1, 0]], Ts: 0.01}
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 4
law:
  type: plant-inverse
  learning_gain: 0.8
  q_filter: {type: butterworth, order: 2, cutoff_hz: 10}
"""

LTI_CONSTRAINED = """plant: {A: [[0.5]], B: [[1]], C: [[1]], Ts: 0.01}
reference: ref.csv
reference_inputs: []
correction_inputs: [0]
trials: 3
law: {type: constrained-norm-optimal, Q: 1, R: 0.01, u_min: [-2], u_max: [2], backend: ipm}
"""

DESIGN = """name: siso
sample_time_s: 0.001
samples: 1500
channels:
  - name: x
    error_column: e_x
    error_sign: -1
    corrects: r_x
    unit: rad
    learning_filter:
      type: inverse
      domain: continuous
      numerator: [986.9604401089358]
      denominator: [1, 43.982297150257104, 986.9604401089358]
    q_filter: {type: butterworth, order: 5, cutoff_hz: 10}
"""

IDENTIFY = """logs:
  estimation: rigid_drive.csv
columns:
  input: u
  outputs: [{name: q, unit: rad}]
model: {kind: rigid, friction_velocity_scale: 0.01}
parameters:
  J: {value: 0.08, lower: 0.0}
  d: 0.1
  f_c: 0.2
  tau_0: {value: 0.0, scale: 1.0}
estimator: {method: output_error, shooting_interval: 100, max_iterations: 10}
"""

IDENTIFY_TWO_MASS = """logs:
  estimation: two_mass_drive.csv
columns:
  input: u
  outputs: [{name: theta_m, unit: rad}, {name: theta_l, unit: rad}]
model: {kind: two_mass, friction_velocity_scale: 0.01}
parameters:
  N: {value: 10, fixed: true}
  J_m: 0.005
  d_m: 0.001
  f_mc: 0.02
  J_l: 2.5
  d_l: 0.5
  f_lc: 1.0
  tau_l: 0.5
  k_r: 4000
  d_r: 8
estimator: {method: output_error, shooting_interval: 100, max_iterations: 5}
robot_export: {joint: joint2}
"""

SWEEP = """command: lti
config: lti.yaml
grid:
  law.S: [1.0e-3, 1.0e-1]
"""


def reference_csv(n=300, ts=0.01, cols=1):
    import math
    lines = ["t," + ",".join("y" if cols == 1 else f"y{i + 1}" for i in range(cols))]
    for k in range(n):
        v = math.sin(math.pi * k / n) ** 2
        lines.append(f"{k * ts:.10g}," + ",".join(f"{v * (i + 1):.12g}" for i in range(cols)))
    return "\n".join(lines) + "\n"


def trial_log_csv():
    import math
    lines = ["t,e_x"]
    for k in range(1500):
        lines.append(f"{k * 1e-3:.10g},{1e-3 * math.sin(2 * math.pi * k / 1500):.12g}")
    return "\n".join(lines) + "\n"


def filter_log_csv():
    import math
    lines = ["t[s],a[rad],b"]
    for k in range(400):
        t = k * 1e-3
        lines.append(f"{t:.10g},{1.5 + 0.3 * math.sin(2 * math.pi * 60 * t):.12g},{math.cos(t):.12g}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Mutations of a text or binary file: (label, bytes).

def mutations(data, rng, count):
    out = []
    n = len(data)
    out.append(("empty", b""))
    for frac in (0.1, 0.5, 0.9, 0.99):
        out.append((f"truncated {frac}", data[: int(n * frac)]))
    out.append(("binary garbage", bytes(rng.getrandbits(8) for _ in range(512))))
    out.append(("NUL inside", data[: n // 2] + b"\0" + data[n // 2:]))
    out.append(("latin-1 byte", data[: n // 3] + b"\xff\xfe" + data[n // 3:]))
    out.append(("10 MB value", data + b"\nhuge: " + b"x" * 10_000_000 + b"\n"))
    out.append(("10 MB line", b"x" * 10_000_000))
    lines = data.split(b"\n")
    number = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
    replacements = [b"1e300", b"-1e300", b"0", b"-1", b"1e9", b".nan", b".inf", b"-.inf", b"''",
                    b"[]", b"{}", b"[1, 2", b"abc", b"2147483648", b"1e-300", b"null", b"~",
                    b"[[1, 2], [3]]", b"*a", b"&a [*a]", b'"' + b"y" * 5000 + b'"']
    for i in range(count):
        kind = rng.randrange(9)
        d = bytearray(data)
        if kind == 0 and n:  # bit flips
            for _ in range(rng.randint(1, 8)):
                j = rng.randrange(n)
                d[j] ^= 1 << rng.randrange(8)
            out.append((f"bit flips {i}", bytes(d)))
        elif kind == 1 and len(lines) > 1:  # delete a line
            k = rng.randrange(len(lines))
            out.append((f"line {k + 1} deleted", b"\n".join(lines[:k] + lines[k + 1:])))
        elif kind == 2 and len(lines) > 1:  # duplicate a line
            k = rng.randrange(len(lines))
            out.append((f"line {k + 1} doubled", b"\n".join(lines[:k + 1] + lines[k:])))
        elif kind in (3, 4, 5):  # replace a number
            spots = list(number.finditer(data))
            if spots:
                m = rng.choice(spots)
                r = rng.choice(replacements)
                out.append((f"number at {m.start()} -> {r[:20]!r}",
                            data[: m.start()] + r + data[m.end():]))
        elif kind == 6 and n:  # insert random bytes
            j = rng.randrange(n)
            junk = bytes(rng.choice(b":-[]{},'\"#&*!|>%@` \n\t") for _ in range(rng.randint(1, 6)))
            out.append((f"junk at {j}", data[:j] + junk + data[j:]))
        elif kind == 7 and len(lines) > 2:  # swap two lines
            a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
            ls = list(lines)
            ls[a], ls[b] = ls[b], ls[a]
            out.append((f"lines {a + 1} and {b + 1} swapped", b"\n".join(ls)))
        elif kind == 8 and len(lines) > 1:  # indent a line differently
            k = rng.randrange(len(lines))
            ls = list(lines)
            ls[k] = b"   " + ls[k] if rng.random() < 0.5 else ls[k].lstrip()
            out.append((f"line {k + 1} reindented", b"\n".join(ls)))
    return out


# --------------------------------------------------------------------------
# Cases: a folder with inputs, the command line, the files that are inputs.

class Case:
    def __init__(self, command, label, files, args, out="out", expect_out=None):
        self.command = command   # the ilc subcommand, for the counts
        self.label = label
        self.files = files       # {name: bytes} written into the case folder
        self.args = args         # argv after `ilc`, {dir} = the case folder
        self.out = out           # the --out folder's name in the case folder (None: none)
        self.expect_out = expect_out  # a file a successful run writes into out


def lti_cases(rng, per_seed):
    refs = {"ref.csv": reference_csv().encode(), "ref2.csv": reference_csv(cols=2).encode()}
    cases = []
    seeds = {"norm-optimal": LTI_PLANT, "pd": LTI_PD, "plant-inverse": LTI_INVERSE,
             "constrained": LTI_CONSTRAINED}
    for name, text in seeds.items():
        for label, data in mutations(text.encode(), rng, per_seed):
            files = dict(refs, **{"lti.yaml": data})
            cases.append(Case("lti", f"lti {name}: config {label}", files,
                              ["lti", "{dir}/lti.yaml", "--out", "{dir}/out", "-q"],
                              expect_out="summary.json"))
    # The reference CSV mutated.
    for label, data in mutations(refs["ref.csv"], rng, per_seed):
        files = dict(refs, **{"lti.yaml": LTI_PLANT.encode(), "ref.csv": data})
        cases.append(Case("lti", f"lti: reference {label}", files,
                          ["lti", "{dir}/lti.yaml", "--out", "{dir}/out", "-q"],
                          expect_out="summary.json"))
    # Runs that diverge (exit 2, the folder written whole with the finite
    # trials): a learning gain or a PD gain far too large, a plant whose
    # trial 0 overflows.
    diverging = {
        "plant-inverse gain 1e12": LTI_INVERSE.replace("learning_gain: 0.8", "learning_gain: 1e12"),
        "plant-inverse gain 1e308": LTI_INVERSE.replace("learning_gain: 0.8", "learning_gain: 1e308"),
        "pd kp 1e308": LTI_PD.replace("kp: [[0.1125, -0.0625], [-0.05, 0.25]]", "kp: [[1e308, 0], [0, 1e308]]"),
        "pd kd 1e200": LTI_PD.replace("kd: [[0.8875, 0.0625], [-0.2, 1.0]]", "kd: [[1e200, 0], [0, 1e200]]"),
        "constrained unstable plant": LTI_CONSTRAINED.replace("A: [[0.5]]", "A: [[1e150]]"),
        "norm-optimal unstable plant": LTI_PLANT.replace("A: [[1.8, -1.14, 0.272]", "A: [[1e150, -1.14, 0.272]"),
    }
    for name, text in diverging.items():
        assert text not in (LTI_INVERSE, LTI_PD, LTI_CONSTRAINED, LTI_PLANT), name
        cases.append(Case("lti", f"lti: diverging {name}", dict(refs, **{"lti.yaml": text.encode()}),
                          ["lti", "{dir}/lti.yaml", "--out", "{dir}/out", "-q"],
                          expect_out="summary.json"))
    # Aliasing: --out is the folder of the inputs, the config, a link to it.
    base = dict(refs, **{"lti.yaml": LTI_PLANT.encode()})
    for label, out in (("--out is the inputs' folder", "{dir}"),
                       ("--out is the inputs' folder via ./", "{dir}/./"),
                       ("--out is the config", "{dir}/lti.yaml"),
                       ("--out is a .txt name", "{dir}/x.txt")):
        cases.append(Case("lti", f"lti: {label}", base, ["lti", "{dir}/lti.yaml", "--out", out, "-q"],
                          out=None))
    renamed = dict(base)
    renamed["summary.json"] = renamed.pop("lti.yaml")
    cases.append(Case("lti", "lti: config named summary.json in --out", renamed,
                      ["lti", "{dir}/out/summary.json", "--out", "{dir}/out", "-q"], out=None))
    return cases


def update_cases(rng, per_seed):
    base = {"design.yaml": DESIGN.encode(), "trial.csv": trial_log_csv().encode()}
    cases = []
    args = ["update", "--design", "{dir}/design.yaml", "--log", "{dir}/trial.csv", "--out",
            "{dir}/out", "--quiet"]
    for label, data in mutations(base["design.yaml"], rng, per_seed):
        cases.append(Case("update", f"update: design {label}", dict(base, **{"design.yaml": data}),
                          args, expect_out="state.json"))
    for label, data in mutations(base["trial.csv"], rng, per_seed // 2):
        cases.append(Case("update", f"update: log {label}", dict(base, **{"trial.csv": data}), args,
                          expect_out="state.json"))
    # A state from a first run, then mutated.
    state_args = args[:6] + ["--state", "{dir}/state.json"] + args[6:]
    state = (b'{"format": "ilc-learning-state", "version": 1, "iteration": 1, "design": '
             b'{"name": "siso", "fingerprint": "", "sample_time_s": 0.001, "samples": 1500, '
             b'"channels": ["x"]}, "corrections": {"x": [' + b", ".join([b"0.0"] * 1500) +
             b"]}, \"history\": []}")
    for label, data in mutations(state, rng, per_seed // 2):
        cases.append(Case("update", f"update: state {label}", dict(base, **{"state.json": data}),
                          state_args, expect_out="state.json"))
    for label, out in (("--out is the inputs' folder", "{dir}"), ("--out is the log", "{dir}/trial.csv")):
        cases.append(Case("update", f"update: {label}", base, args[:6] + ["--out", out], out=None))
    return cases


def filter_cases(rng, per_seed):
    base = {"log.csv": filter_log_csv().encode()}
    args = ["filter", "{dir}/log.csv", "--out", "{dir}/out/f.csv", "--columns", "a",
            "--lowpass", "20"]
    cases = []
    for label, data in mutations(base["log.csv"], rng, per_seed):
        cases.append(Case("filter", f"filter: log {label}", {"log.csv": data}, args, out=None))
    mat = (ROOT / "fuzz" / "corpus" / "log_mat" / "log_vectors.mat").read_bytes()
    mat_args = ["filter", "{dir}/log.mat", "--out", "{dir}/out/f.csv", "--columns", "x",
                "--lowpass", "0.2"]
    for label, data in mutations(mat, rng, per_seed):
        cases.append(Case("filter", f"filter: .mat {label}", {"log.mat": data}, mat_args, out=None))
    bad_options = [["--columns", ""], ["--columns", "a,a"], ["--columns", "t"], ["--lowpass", "0"],
                   ["--lowpass", "1e300"], ["--lowpass", "nan"], ["--order", "0"],
                   ["--order", "100000"], ["--time-column", ""], ["--time-column", "zz"],
                   ["--zero-phase"], ["--out", "{dir}/log.csv"], ["--out", "{dir}/x.txt"]]
    for extra in bad_options:
        a = list(args)
        for i in range(0, len(extra) - 1, 2):
            if extra[i] in a:
                a[a.index(extra[i]) + 1] = extra[i + 1]
            else:
                a += extra[i:i + 2]
        if len(extra) == 1:
            a += extra
        cases.append(Case("filter", f"filter: options {' '.join(extra)}", base, a, out=None))
    return cases


def identify_cases(rng, per_seed):
    log = (ROOT / "tests" / "identification" / "data" / "rigid_drive.csv").read_bytes()
    base = {"identify.yaml": IDENTIFY.encode(), "rigid_drive.csv": log}
    args = ["identify", "{dir}/identify.yaml", "--out", "{dir}/out", "-q"]
    cases = []
    for label, data in mutations(base["identify.yaml"], rng, per_seed):
        cases.append(Case("identify", f"identify: config {label}",
                          dict(base, **{"identify.yaml": data}), args, expect_out="parameters.json"))
    for label, data in mutations(log, rng, per_seed // 2):
        cases.append(Case("identify", f"identify: log {label}", dict(base, **{"rigid_drive.csv": data}),
                          args, expect_out="parameters.json"))
    for label, out in (("--out is the inputs' folder", "{dir}"), ("--out is the config", "{dir}/identify.yaml")):
        cases.append(Case("identify", f"identify: {label}", base, args[:2] + ["--out", out], out=None))
    # Starting values of a two-mass drive that make the model singular or
    # overflow (refused at their key), or that the estimator cannot evaluate.
    two_mass = {"identify.yaml": IDENTIFY_TWO_MASS.encode(),
                "two_mass_drive.csv": (ROOT / "tests" / "identification" / "data" /
                                       "two_mass_drive.csv").read_bytes()}
    for key, start, value in (("J_m", "0.005", "0"), ("J_m", "0.005", "-1"), ("J_m", "0.005", "1e-300"),
                              ("J_m", "0.005", "1e-12"), ("k_r", "4000", "1e300"), ("k_r", "4000", "0"),
                              ("J_l", "2.5", "1e300"), ("d_r", "8", "1e300"), ("d_r", "8", "0"),
                              ("N", "{value: 10, fixed: true}", "{value: 1e300, fixed: true}")):
        text = IDENTIFY_TWO_MASS.replace(f"  {key}: {start}\n", f"  {key}: {value}\n")
        assert text != IDENTIFY_TWO_MASS, key
        cases.append(Case("identify", f"identify: two-mass {key} {value}",
                          dict(two_mass, **{"identify.yaml": text.encode()}), args,
                          expect_out="parameters.json"))
    return cases


def simulate_cases(rng, per_seed):
    params = (ROOT / "data" / "robots" / "lcd_robot.yaml").read_bytes()
    base_args = ["simulate", "--out", "{dir}/out", "-q", "--excite", "2", "--duration", "0.5"]
    cases = []
    for label, data in mutations(params, rng, per_seed) + robot_extremes(params):
        cases.append(Case("simulate", f"simulate: params {label}", {"robot.yaml": data},
                          base_args + ["--params", "{dir}/robot.yaml"], expect_out="summary.json"))
    bad = [["--duration", "1e9"], ["--duration", "-1"], ["--duration", "nan"], ["--height", "100"],
           ["--height", "nan"], ["--amplitude", "1e300"], ["--f-min", "30", "--f-max", "2"],
           ["--f-max", "1e9"], ["--components", "10000", "--signal", "multisine"],
           ["--ramp", "100"], ["--tracker-noise", "1e300"], ["--extension", "1e9"]]
    for extra in bad:
        cases.append(Case("simulate", f"simulate: {' '.join(extra)}", {}, base_args + extra,
                          expect_out="summary.json"))
    # Corrections for the task run: a mutated corrections.csv.
    corr = ["t,r_q1,r_q2"] + [f"{k * 1e-3:.6g},0,0" for k in range(50)]
    for label, data in mutations("\n".join(corr).encode() + b"\n", rng, per_seed // 3):
        cases.append(Case("simulate", f"simulate: corrections {label}", {"corrections.csv": data},
                          ["simulate", "--out", "{dir}/out", "-q", "--corrections",
                           "{dir}/corrections.csv"], expect_out="summary.json"))
    cases.append(Case("simulate", "simulate: --params is a folder", {},
                      ["simulate", "--out", "{dir}/out", "-q", "--params", "{dir}"], out=None))
    return cases


# Robot parameters of absurd magnitude (refused where the file is read) and
# in-range ones the simulation cannot integrate (a clear exit 2): (label,
# text after which the key comes, the key's line as shipped, replacement).
ROBOT_EXTREMES = [
    ("joint1 jm 1e-300", "joint1:", b"jm_kgm2: 4.0e-3", b"jm_kgm2: 1e-300"),
    ("joint1 jm 0", "joint1:", b"jm_kgm2: 4.0e-3", b"jm_kgm2: 0"),
    ("joint1 jm 1e-9", "joint1:", b"jm_kgm2: 4.0e-3", b"jm_kgm2: 1e-9"),
    ("joint2 kr2 1e300", "joint2:", b"kr2: 3.953e6", b"kr2: 1e300"),
    ("joint2 kr2 1e12", "joint2:", b"kr2: 3.953e6", b"kr2: 1e12"),
    ("joint2 dl 1e-300", "joint2:", b"dl: 18", b"dl: 1e-300"),
    ("joint2 n1 1e-300", "joint2:", b"n1: 5", b"n1: 1e-300"),
    ("joint3 dr2 -1", "joint3:", b"dr2: 1.405e4", b"dr2: -1"),
    ("link2 izz 1e-300", "link2:", b"izz_kgm2: 60", b"izz_kgm2: 1e-300"),
    ("carriage mass 1e300", "inertia:", b"carriage_mass_kg: 1500", b"carriage_mass_kg: 1e300"),
    ("torsion k3 1e-300", "torsion:", b"k3_nm_per_rad: 4.347e6", b"k3_nm_per_rad: 1e-300"),
    ("arm length 1e-300", "geometry:", b"arm_link_length_m: 1.0", b"arm_link_length_m: 1e-300"),
]


def robot_extremes(params):
    out = []
    for label, after, key, value in ROBOT_EXTREMES:
        start = params.find(after.encode())
        at = params.find(key, start)
        assert start >= 0 and at >= 0, label
        out.append((label, params[:at] + value + params[at + len(key):]))
    return out


def robot_cases(rng, per_seed):
    params = (ROOT / "data" / "robots" / "lcd_robot.yaml").read_bytes()
    cases = []
    for label, data in robot_extremes(params):
        cases.append(Case("reproduce-paper", f"reproduce-paper: params {label}", {"robot.yaml": data},
                          ["reproduce-paper", "--out", "{dir}/out", "--iterations", "1", "--quiet",
                           "--params", "{dir}/robot.yaml"], expect_out="summary.json"))
        cases.append(Case("compare", f"compare: params {label}", {"robot.yaml": data},
                          ["compare", "--out", "{dir}/out", "--iterations", "1", "--methods", "paper",
                           "-q", "--params", "{dir}/robot.yaml"], expect_out="summary.json"))
    rp = ["reproduce-paper", "--out", "{dir}/out", "--iterations", "1", "--quiet"]
    for label, data in mutations(params, rng, per_seed):
        cases.append(Case("reproduce-paper", f"reproduce-paper: params {label}", {"robot.yaml": data},
                          rp + ["--params", "{dir}/robot.yaml"], expect_out="summary.json"))
    for extra in (["--heights", "0"], ["--heights", "1e9"], ["--heights", "nan"],
                  ["--q-cutoff", "600"], ["--taper-start", "9", "--taper-end", "9"],
                  ["--taper-start", "2.6", "--taper-end", "2.7"], ["--taper-end", "10"],
                  ["--taper-start", "5.3"], ["--gain", "10", "--taper-end", "5"],
                  ["--iterations", "-1"], ["--out", "{dir}/robot.yaml"]):
        cases.append(Case("reproduce-paper", f"reproduce-paper: {' '.join(extra)}",
                          {"robot.yaml": params}, rp + extra, expect_out="summary.json"))
    cp = ["compare", "--out", "{dir}/out", "--iterations", "1", "--methods", "paper", "-q"]
    for label, data in mutations(params, rng, max(per_seed // 3, 3)):
        cases.append(Case("compare", f"compare: params {label}", {"robot.yaml": data},
                          cp + ["--params", "{dir}/robot.yaml"], expect_out="summary.json"))
    solver = b"solver:\n  riccati: {}\n"
    for label, data in mutations(solver, rng, per_seed // 2):
        cases.append(Case("compare", f"compare: solver file {label}", {"solver.yaml": data},
                          cp + ["--solver", "{dir}/solver.yaml"], expect_out="summary.json"))
    for extra in (["--heights", "-5"], ["--s-weight", "0"], ["--r-weight", "nan"],
                  ["--error-filter", "1e9"], ["--methods", "nonsense"]):
        cases.append(Case("compare", f"compare: {' '.join(extra)}", {}, cp + extra,
                          expect_out="summary.json"))
    return cases


def sweep_cases(rng, per_seed):
    refs = {"ref.csv": reference_csv().encode(), "lti.yaml": LTI_PLANT.encode()}
    cases = []
    bad_specs = [
        b"command: nonsense\n", b"command: lti\n", b"command: lti\nconfig: missing.yaml\ngrid: {trials: [2]}\n",
        b"command: lti\nconfig: lti.yaml\ngrid: {law.gian: [1]}\n",
        b"command: lti\nconfig: lti.yaml\ngrid: {trials: ['x']}\n",
        b"command: lti\nconfig: lti.yaml\ngrid: {trials: []}\n",
        b"command: lti\nconfig: lti.yaml\nsamples: -1\ndistributions: {law.S: {uniform: [1, 0]}}\n",
        b"command: lti\nconfig: lti.yaml\nsamples: 1000000000\ndistributions: {law.S: {uniform: [0, 1]}}\n",
        b"command: lti\nconfig: lti.yaml\ngrid: {trials: [2]}\ncolumns: {x: nonexistent[[}\n",
        b"[1, 2, 3]\n", b"\0\0\0",
    ]
    for i, spec in enumerate(bad_specs):
        cases.append(Case("sweep", f"sweep: bad spec {i}", dict(refs, **{"spec.yaml": spec}),
                          ["sweep", "{dir}/spec.yaml", "--out", "{dir}/out", "--workers", "1", "-q"],
                          expect_out="sweep.json"))
    for label, data in mutations(SWEEP.encode(), rng, per_seed // 3):
        if label.startswith("10 MB") or label.startswith("truncated 0.99"):
            continue
        cases.append(Case("sweep", f"sweep: spec {label}", dict(refs, **{"spec.yaml": data}),
                          ["sweep", "{dir}/spec.yaml", "--out", "{dir}/out", "--workers", "1", "-q"],
                          expect_out="sweep.json"))
    cases.append(Case("sweep", "sweep: --out is the spec's folder", dict(refs, **{"spec.yaml": SWEEP.encode()}),
                      ["sweep", "{dir}/spec.yaml", "--out", "{dir}", "--workers", "1", "-q"], out=None))
    return cases


# --------------------------------------------------------------------------

def clear_message(stderr, case, folder):
    lines = [l for l in stderr.splitlines() if ": error: " in l]
    if not lines:
        return False, "no 'error:' line"
    message = lines[-1].split(": error: ", 1)[1]
    if len(message) >= 300:
        return False, f"{len(message)} characters"
    # Quoted text is the user's own (a cell, a value): not searched for
    # internal names.
    if INTERNAL.search(re.sub(r"'.*'", "''", message)):
        return False, "internal name"
    # A failed computation (exit 2) names the output that records it.
    names = [str(folder)] + list(case.files) + ["--", "field '", "key", "option", "summary.json",
                                                "parameters.json", "points/"]
    if re.search(r":\d+:", message) or any(n in message for n in names):
        return True, ""
    # A quoted key of the input ('samples', parameter 'law.S'): written
    # as "key:" in one of the input files.
    text = b"\n".join(case.files.values())
    for token in re.findall(r"'([A-Za-z_][\w.\[\]]*)'", message):
        key = token.split(".")[-1].split("[")[0].encode()
        if re.search(rb"(^|[\s{,])" + re.escape(key) + rb"\s*:", text):
            return True, ""
    return False, "names no file, line, key or option"


def run_case(ilc, case, root, index):
    folder = Path(root) / f"c{index:05d}"
    folder.mkdir()
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    out_dir = folder / case.out if case.out else None
    if out_dir is not None:
        out_dir.mkdir()
        (out_dir / "marker.txt").write_text("from before the run\n")
        before_out = tree_digest(out_dir)
    before = {n: sha(folder / n) for n in case.files}
    argv = [ilc] + [a.replace("{dir}", str(folder)) for a in case.args]
    start = time.monotonic()
    try:
        p = subprocess.run(argv, capture_output=True, timeout=TIMEOUT_S,
                           env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        code, stderr = p.returncode, p.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        code, stderr = None, ""
    seconds = time.monotonic() - start
    result = {"case": case, "code": code, "seconds": seconds, "flags": [], "why": ""}
    for n, digest in before.items():
        p = folder / n
        if not p.exists() or sha(p) != digest:
            result["flags"].append("overwritten")
            result["why"] = f"{n} changed"
    if out_dir is not None:
        if not out_dir.exists():
            if code == 0:
                result["flags"].append("mixed")
                result["why"] = "--out folder gone after success"
        else:
            after = tree_digest(out_dir)
            new = "marker.txt" not in after and (not case.expect_out or case.expect_out in after)
            if code == 0 and not new:
                result["flags"].append("mixed")
                result["why"] = f"after success: {sorted(after)[:6]}"
            elif code != 0 and after != before_out and not (code == 2 and new):
                # A failed computation (exit 2) writes the outputs that
                # record the failure, whole; other failures write nothing.
                result["flags"].append("mixed")
                result["why"] = f"after failure (exit {code}): {sorted(after)[:6]}"
    if code is None:
        result["kind"] = "hang"
    elif code < 0 or code not in (0, 1, 2, 3):
        result["kind"] = "crash"
        result["why"] = f"exit {code}: {stderr[-300:]}"
    elif code == 0:
        result["kind"] = "ok"
    else:
        ok, why = clear_message(stderr, case, folder)
        result["kind"] = "clear" if ok else "unclear"
        if not ok:
            lines = [l for l in stderr.splitlines() if l.strip()]
            result["why"] = why + ": " + (lines[-1][:400] if lines else "(no output)")
            result["why"] = result["why"].replace(str(folder), "DIR")
    shutil.rmtree(folder, ignore_errors=True)
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ilc", default=str(ROOT / "build" / "apps" / "ilc"))
    ap.add_argument("--results", default=str(ROOT / "tests" / "hostile" / "results.md"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--per-seed", type=int, default=60, help="random mutations per seed file")
    ap.add_argument("--only", default="", help="comma separated commands")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    n = args.per_seed
    cases = (lti_cases(rng, n) + update_cases(rng, n) + filter_cases(rng, n) +
             identify_cases(rng, n // 2) + simulate_cases(rng, n // 3) + robot_cases(rng, n // 6) +
             sweep_cases(rng, n // 3))
    if args.only:
        keep = set(args.only.split(","))
        cases = [c for c in cases if c.command in keep]
    started = time.monotonic()
    results = []
    with tempfile.TemporaryDirectory(prefix="ilc_hostile_") as root:
        with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(run_case, args.ilc, c, root, i) for i, c in enumerate(cases)]
            for k, f in enumerate(cf.as_completed(futures)):
                results.append(f.result())
                if (k + 1) % 100 == 0:
                    print(f"hostile: {k + 1}/{len(cases)} inputs, {time.monotonic() - started:.0f} s",
                          file=sys.stderr)
    elapsed = time.monotonic() - started
    kinds = ["ok", "clear", "unclear", "crash", "hang"]
    commands = []
    for c in cases:
        if c.command not in commands:
            commands.append(c.command)
    table = ["| command | inputs | ok (exit 0) | clear errors | unclear errors | crashes | hangs "
             "| inputs overwritten | mixed folders |", "|---|---|---|---|---|---|---|---|---|"]
    totals = {k: 0 for k in kinds + ["overwritten", "mixed", "inputs"]}
    for command in commands + ["all"]:
        rs = [r for r in results if command == "all" or r["case"].command == command]
        row = {k: sum(1 for r in rs if r["kind"] == k) for k in kinds}
        row["overwritten"] = sum(1 for r in rs if "overwritten" in r["flags"])
        row["mixed"] = sum(1 for r in rs if "mixed" in r["flags"])
        if command == "all":
            totals = dict(row, inputs=len(rs))
        table.append(f"| {command} | {len(rs)} | " + " | ".join(
            str(row[k]) for k in kinds + ["overwritten", "mixed"]) + " |")
    bad = [r for r in results if r["kind"] in ("unclear", "crash", "hang") or r["flags"]]
    lines = ["# Hostile-input run", "",
             f"`python3 tests/hostile/run_hostile.py --seed {args.seed} --per-seed {n}` "
             f"({len(cases)} inputs, {elapsed:.0f} s with {args.jobs} jobs, timeout {TIMEOUT_S} s). "
             "Classes as in the script's docstring.", "", *table, ""]
    if bad:
        lines += ["## Not clear, crashed, hung, overwrote an input or mixed a folder", ""]
        for r in sorted(bad, key=lambda r: r["case"].label):
            lines.append(f"- {r['kind']} {' '.join(r['flags'])} — {r['case'].label}: {r['why']}")
        lines.append("")
    Path(args.results).write_text("\n".join(lines))
    print("\n".join(table))
    print(f"hostile: {len(cases)} inputs in {elapsed:.0f} s; results in {args.results}")
    return 0 if totals["crash"] == totals["hang"] == totals["overwritten"] == totals["mixed"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
