#!/usr/bin/env bash
# Installs what is missing, builds, runs the six fuzzers for 20 s each
# under ASan/UBSan (scripts/fuzz.sh: 120 s of fuzzing, one harness per
# core at a time, and its table of executions and findings per harness),
# then the whole test suite (CTest),
# whose summary line closes the output.
#   scripts/test.sh [--sanitize]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=$(bash "$root/scripts/build.sh" "$@" | tail -1)
export OPENBLAS_NUM_THREADS=1

# The fuzzers (clang++, libFuzzer): 6 harnesses x 20 s.
bash "$root/scripts/fuzz.sh" 20

if [ "${1:-}" = "--sanitize" ]; then
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  ctest --test-dir "$build_dir" -j"$(nproc)" --output-on-failure -LE consumer
else
  ctest --test-dir "$build_dir" -j"$(nproc)" --output-on-failure
fi
