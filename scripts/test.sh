#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (CTest).
#   scripts/test.sh [--sanitize]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=$(bash "$root/scripts/build.sh" "$@" | tail -1)
export OPENBLAS_NUM_THREADS=1
if [ "${1:-}" = "--sanitize" ]; then
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  ctest --test-dir "$build_dir" -j"$(nproc)" --output-on-failure -LE consumer
else
  ctest --test-dir "$build_dir" -j"$(nproc)" --output-on-failure
fi
