#!/usr/bin/env bash
# Builds and runs every benchmark, saving Google Benchmark JSON under
# benchmarks/results/<name>.json (BLAS single-threaded).
#   scripts/benchmarks.sh [FILTER-REGEX]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=$(bash "$root/scripts/build.sh" | tail -1)
export OPENBLAS_NUM_THREADS=1
mkdir -p "$root/benchmarks/results"
for exe in "$build_dir"/benchmarks/*_benchmark; do
  name=$(basename "$exe")
  echo "== $name"
  "$exe" --benchmark_filter="${1:-.}" --benchmark_out="$root/benchmarks/results/$name.json.tmp" \
    --benchmark_out_format=json --benchmark_counters_tabular=true
  mv "$root/benchmarks/results/$name.json.tmp" "$root/benchmarks/results/$name.json"
done
