#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (CTest),
# then the fuzzers for 20 s each under ASan/UBSan (scripts/fuzz.sh).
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

# The fuzzers (clang++, libFuzzer): 3 harnesses x 20 s, after the tests.
bash "$root/scripts/fuzz.sh" 20
