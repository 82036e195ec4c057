#!/usr/bin/env python3
"""Compares two trees of output folders of the same runs (before and after a
change that must not change results):

  scripts/compare_summaries.py OLD NEW

For every folder OLD/<name>/ holding a summary.json: NEW/<name>/summary.json
has the same content but for timings (keys ending in time_s, and the times
at the end of the "report" and "setup" texts), and errors.csv and
corrections.csv (ilc lti's outputs) are byte-identical. Prints one line per
folder; exits 1 if any differs."""
import filecmp, json, os, re, sys
old, new = sys.argv[1:3]
TIMING = re.compile(r"time_s$")
def strip(x, key=""):
    if isinstance(x, dict):
        return {k: strip(v, k) for k, v in x.items() if not TIMING.search(k)}
    if isinstance(x, list):
        return [strip(v, key) for v in x]
    if isinstance(x, str) and key in ("report", "setup"):
        # reports end with a time: "..., 0.95 s" or "..., 1.2 ms"
        return re.sub(r"[0-9.e+-]+ m?s\b", "<t>", x)
    return x
bad = 0
for name in sorted(os.listdir(old)):
    a = os.path.join(old, name, "summary.json")
    if not os.path.isfile(a):
        continue
    b = os.path.join(new, name, "summary.json")
    sa, sb = strip(json.load(open(a))), strip(json.load(open(b)))
    same = sa == sb
    csv = all(not os.path.exists(os.path.join(old, name, f)) or filecmp.cmp(os.path.join(old, name, f), os.path.join(new, name, f), shallow=False)
              for f in ("errors.csv", "corrections.csv"))
    print(f"{name}: summary {'identical' if same else 'DIFFERS'}, CSVs {'identical' if csv else 'DIFFER'}")
    if not same:
        for k in sa:
            if sa.get(k) != sb.get(k):
                print("   ", k, str(sa.get(k))[:200], "|", str(sb.get(k))[:200])
    bad += (not same) + (not csv)
sys.exit(1 if bad else 0)
