#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the study,
# writing numbers (JSON, printed tables) and plots (PNG) under out/study/.
#   scripts/study.sh [OUT_DIR]
# Stages (each one a plain `ilc` command you can run by hand):
#   1. the LTI sandbox examples (examples/lti/*.yaml): plant-inverse with a
#      zero-phase Q-filter, norm-optimal on a non-minimum-phase plant, PD;
#   2. the uncompensated robot task at six heights (`ilc simulate`), with
#      the section-7 numbers in a table and fig. 4 per height;
#   3. the paper's serial ILC (`ilc reproduce-paper`) and the comparison with
#      norm-optimal ILC (`ilc compare`), when the `ilc` command offers them.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/out/study}
build_dir=$(bash "$root/scripts/build.sh" --target ilc | tail -1)
ilc="$build_dir/apps/ilc"
export OPENBLAS_NUM_THREADS=1
mkdir -p "$out"

"$ilc" version

echo "== LTI sandbox"
for config in "$root"/examples/lti/*.yaml; do
  name=$(basename "$config" .yaml)
  "$ilc" lti "$config" --out "$out/lti/$name"
done
python3 - "$out/lti" <<'PY'
import json, pathlib, sys
print(f"{'example':<22}{'trials':>7}{'first error norm':>18}{'last error norm':>17}{'ratio':>10}")
for summary in sorted(pathlib.Path(sys.argv[1]).glob("*/summary.json")):
    norms = json.loads(summary.read_text())["error_norms"]
    print(f"{summary.parent.name:<22}{len(norms):>7}{norms[0]:>18.4g}{norms[-1]:>17.4g}{norms[-1]/norms[0]:>10.2e}")
PY

echo "== robot: the uncompensated Joint 6 task over the heights (docs/robot.md, Calibration)"
for height in 1.6 2.5 3.5 4.5 5.5 6.1; do
  "$ilc" simulate --height "$height" --out "$out/simulate/h$height" --quiet
done
python3 - "$out/simulate" <<'PY'
import json, pathlib, sys
keys = ["tip_x_min_mm", "tip_x_max_mm", "tip_x_rms_mm", "dominant_frequency_hz",
        "torsional_mode_hz", "phi_e_twist_correlation", "real_time_factor"]
print(f"{'height m':>9}" + "".join(f"{k:>24}" for k in keys))
rows = []
for summary in pathlib.Path(sys.argv[1]).glob("h*/summary.json"):
    rows.append((float(summary.parent.name[1:]), json.loads(summary.read_text())))
for height, s in sorted(rows):
    print(f"{height:>9.1f}" + "".join(f"{s[k]:>24.3f}" for k in keys))
print("targets at 6.1 m (docs/robot.md, Calibration): tip X min -8..-6 mm, max +1..+3 mm, RMS 1.5..2.5 mm,")
print("peak < 2 Hz, torsional mode 3..4 Hz, corr(phi_e, ph3+ph4) >= 0.98")
PY

if "$ilc" --help | grep -q "reproduce-paper"; then
  echo "== robot study: the paper's serial ILC at the highest position"
  "$ilc" reproduce-paper --out "$out/paper"
  echo "== robot study: the same law over the heights"
  "$ilc" reproduce-paper --heights 1.6,3.5,6.1 --quiet --out "$out/paper_heights"
  python3 - "$out/paper_heights/summary.json" <<'PY'
import json, sys
keys = ["tip_x_rms_mm_first", "tip_x_rms_mm_after_iteration_1", "tip_x_rms_mm_last",
        "tip_x_floor_rms_mm", "peak_to_peak_reduction_percent"]
print(f"{'height m':>9}" + "".join(f"{k:>32}" for k in keys))
for h in json.load(open(sys.argv[1]))["heights"]:
    print(f"{h['height_m']:>9.1f}" + "".join(f"{h[k]:>32.3f}" for k in keys))
PY
fi
if "$ilc" --help | grep -q "compare"; then
  echo "== robot study: norm-optimal ILC against the paper's scheme"
  "$ilc" compare --out "$out/compare"
  echo "== robot study: the comparison at three heights on both plants (docs/calibration.md)"
  "$ilc" compare --heights 6.1,4.6,3.1 --constrained-backend ipm --quiet --out "$out/compare_heights"
  "$ilc" compare --heights 6.1,4.6,3.1 --constrained-backend ipm --quiet \
    --params "$root/data/robots/lcd_robot_spec.yaml" --out "$out/compare_heights_spec"
  python3 "$root/scripts/compare_plants.py" calibrated="$out/compare_heights" \
    spec="$out/compare_heights_spec" --markdown "$out/compare_plants.md"
fi
echo "study written to $out"
