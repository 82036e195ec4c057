#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the study,
# writing numbers (JSON, printed tables) and plots (PNG) under out/study/.
#   scripts/study.sh [OUT_DIR]
# Stages (each one a plain `ilc` command you can run by hand):
#   1. the LTI sandbox examples (examples/lti/*.yaml): plant-inverse with a
#      zero-phase Q-filter, norm-optimal on a non-minimum-phase plant, PD;
#   2. the robot study (issue 3/4 commands: simulate, reproduce-paper), run
#      when the `ilc` command offers them.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/out/study}
build_dir=$(bash "$root/scripts/build.sh" | tail -1)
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

if "$ilc" --help | grep -q "reproduce-paper"; then
  echo "== robot study: the paper's serial ILC at the highest position"
  "$ilc" reproduce-paper --out "$out/paper"
elif "$ilc" --help | grep -q "simulate"; then
  echo "== robot study: uncompensated task at 6.1 m"
  "$ilc" simulate --height 6.1 --out "$out/simulate"
fi
echo "study written to $out"
