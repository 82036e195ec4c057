#!/usr/bin/env bash
# Installs what is missing, then configures and builds the toolkit.
#   scripts/build.sh [--sanitize] [--build-dir DIR]
# Release by default; --sanitize builds with ASan+UBSan (-O1 -g1) into build-asan/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir="$root/build"
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    # -O1 -g1: line tables keep the sanitizer reports readable; the
    # template-heavy sources compile in less time and memory than at -O2 -g.
    --sanitize) build_dir="$root/build-asan"; extra+=(-DILC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DILC_BUILD_BENCHMARKS=OFF) ;;
    --build-dir) build_dir="$2"; shift ;;
    *) echo "build.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
bash "$root/scripts/setup.sh"
export OPENBLAS_NUM_THREADS=1
cmake -S "$root" -B "$build_dir" "${extra[@]}" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
echo "$build_dir"
