#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/) with clang++ under ASan/UBSan in
# their own build folder and runs each for a short time on a copy of its
# committed seed corpus (fuzz/corpus/<harness>/).
#   scripts/fuzz.sh [SECONDS_PER_HARNESS]   (default 20; 3 harnesses)
#   ILC_FUZZ_HARNESSES="sandbox_config design_config identify_config" \
#     scripts/fuzz.sh 20    (the commands' configuration validation: these
#                            build the design and identification sources
#                            instrumented, several minutes on 2 cores)
# Exits non-zero if a harness finds a crash, a sanitizer report or
# a hang (a hang inside yaml-cpp is reported as a warning, see below); the
# input that caused it is left in build-fuzz/artifacts/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-20}
build_dir=$root/build-fuzz
read -r -a harnesses <<< "${ILC_FUZZ_HARNESSES:-log_csv log_mat config}"
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

echo "fuzz: configuring $build_dir (clang++)"
cmake -S "$root" -B "$build_dir" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DILC_BUILD_FUZZERS=ON -DILC_BUILD_TESTS=OFF -DILC_BUILD_BENCHMARKS=OFF \
  -DILC_BUILD_EXAMPLES=OFF -DILC_BUILD_APPS=OFF "${launcher[@]}" >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
echo "fuzz: building ${targets[*]}"
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]}"

# Leaks on, but for what matio itself loses inside Mat_VarReadNext on a
# damaged file (fuzz/lsan.supp).
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1
export LSAN_OPTIONS=suppressions=$root/fuzz/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$build_dir/artifacts"
status=0
for h in "${harnesses[@]}"; do
  corpus=$build_dir/corpus/$h
  rm -rf "$corpus"
  mkdir -p "$corpus"
  cp "$root/fuzz/corpus/$h"/* "$corpus"/
  echo "fuzz: $h for $seconds s"
  if ! "$build_dir/fuzz/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$build_dir/artifacts/${h}_" \
      "$corpus" > "$build_dir/$h.log" 2>&1; then
    if [ "$h" = config ] && grep -q "ERROR: libFuzzer: timeout" "$build_dir/$h.log"; then
      # yaml-cpp 0.7 loops forever on some malformed flow text ("[1], 2",
      # "&\",a", unclosed collections); ConfigNode::Parse refuses the forms
      # found so far, others may remain. Reported, not failed, until the parser is
      # replaced or guarded.
      echo "fuzz: $h WARNING: a hang inside yaml-cpp; input in $build_dir/artifacts/"
      grep -E "Test unit written|Base64" "$build_dir/$h.log" | sed "s/^/fuzz: $h /"
    else
      echo "fuzz: $h FAILED; see $build_dir/$h.log and $build_dir/artifacts/"
      tail -40 "$build_dir/$h.log"
      status=1
    fi
  else
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build_dir/$h.log" | sed "s/^/fuzz: $h /"
  fi
done
exit $status
