#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/) with clang++ under ASan/UBSan in
# their own build folder and runs each for a short time on a copy of its
# committed seed corpus (fuzz/corpus/<harness>/), as many at a time as the
# machine has cores (6 x 20 s on 2 cores: about 60 s).
#   scripts/fuzz.sh [SECONDS_PER_HARNESS]   (default 20; 6 harnesses)
#   ILC_FUZZ_HARNESSES="config log_csv" scripts/fuzz.sh 60   (some of them)
# The harnesses: the CSV and .mat log readers, the YAML/JSON configuration
# parser, and the configuration validation of `ilc lti` (sandbox_config),
# `ilc update` (design_config) and `ilc identify` (identify_config); the
# last three build instrumented only the sources their checks reach
# (fuzz/CMakeLists.txt lists them), not the solvers or the estimators.
# Exits non-zero if a harness finds a crash, a sanitizer report (memory
# error, undefined behaviour, leak), an input that runs out of memory or a
# hang (an input running longer than 10 s); the input is left in
# build-fuzz/artifacts/. A table of executions, corpus size and findings
# per harness closes the output and is kept in build-fuzz/fuzz-summary.txt.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-20}
build_dir=$root/build-fuzz
read -r -a harnesses <<< \
  "${ILC_FUZZ_HARNESSES:-log_csv log_mat config sandbox_config design_config identify_config}"
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

echo "fuzz: configuring $build_dir (clang++)"
# -O1 with line tables only: the instrumented libraries build in about
# two thirds of the time of -O2 -g, and a report still names file and line.
cmake -S "$root" -B "$build_dir" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
  -DILC_BUILD_FUZZERS=ON -DILC_BUILD_TESTS=OFF -DILC_BUILD_BENCHMARKS=OFF \
  -DILC_BUILD_EXAMPLES=OFF -DILC_BUILD_APPS=OFF "${launcher[@]}" >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
echo "fuzz: building ${targets[*]}"
build_start=$SECONDS
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]}"
build_seconds=$((SECONDS - build_start))

# Leaks on, but for what matio itself loses inside Mat_VarReadNext on a
# damaged file (fuzz/lsan.supp).
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1
export LSAN_OPTIONS=suppressions=$root/fuzz/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$build_dir/artifacts"
status=0
summary=$build_dir/fuzz-summary.txt
{
  printf '%-16s %7s %11s %8s %7s %7s %5s %7s %5s  %s\n' harness seconds executions "exec/s" \
    corpus crashes hangs leaks oom result
} > "$summary"
# One harness: its summary row to $build_dir/$h.row, and on a finding the
# report lines to $build_dir/$h.report.
fuzz_one() {
  local h=$1
  local corpus=$build_dir/corpus/$h log=$build_dir/$h.log
  rm -rf "$corpus" "$build_dir/$h.row" "$build_dir/$h.report"
  mkdir -p "$corpus"
  cp "$root/fuzz/corpus/$h"/* "$corpus"/
  local start=$SECONDS result=ok
  if ! "$build_dir/fuzz/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$build_dir/artifacts/${h}_" \
      "$corpus" > "$log" 2>&1; then
    result=FAILED
  fi
  local elapsed=$((SECONDS - start))
  # libFuzzer stops at its first finding: at most one of these is 1.
  local crashes=0 hangs=0 leaks=0 oom=0
  if grep -q "ERROR: libFuzzer: timeout" "$log"; then
    hangs=1
  elif grep -q "ERROR: LeakSanitizer" "$log"; then
    leaks=1
  elif grep -qE "ERROR: libFuzzer: (out-of-memory|malloc limit)" "$log"; then
    oom=1
  elif [ "$result" = FAILED ]; then
    crashes=1  # a sanitizer report (memory error, undefined behaviour) or a signal
  fi
  local executions rate size
  executions=$(grep -oE "stat::number_of_executed_units: *[0-9]+" "$log" | grep -oE "[0-9]+$" || true)
  rate=$(grep -oE "stat::average_exec_per_sec: *[0-9]+" "$log" | grep -oE "[0-9]+$" || true)
  size=$(find "$corpus" -type f | wc -l)
  if [ "$result" = FAILED ]; then
    {
      echo "fuzz: $h FAILED; see $log and $build_dir/artifacts/"
      grep -E "ERROR:|SUMMARY:|runtime error:|Test unit written|Base64" "$log" | head -20 |
        sed "s/^/fuzz: $h /"
      tail -40 "$log"
    } > "$build_dir/$h.report"
  fi
  printf '%-16s %7s %11s %8s %7s %7s %5s %7s %5s  %s\n' "$h" "$elapsed" "${executions:-?}" \
    "${rate:-?}" "$size" "$crashes" "$hangs" "$leaks" "$oom" "$result" > "$build_dir/$h.row"
}

# As many harnesses at a time as there are cores (each is one process on
# one core), in the order given.
jobs=$(nproc)
fuzz_start=$SECONDS
running=0
for h in "${harnesses[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  echo "fuzz: $h for $seconds s"
  fuzz_one "$h" &
  running=$((running + 1))
done
wait
for h in "${harnesses[@]}"; do
  if [ -f "$build_dir/$h.row" ]; then
    cat "$build_dir/$h.row" >> "$summary"
  else
    printf '%-16s %7s %11s %8s %7s %7s %5s %7s %5s  %s\n' "$h" ? ? ? ? ? ? ? ? FAILED >> "$summary"
  fi
  if [ -f "$build_dir/$h.report" ]; then cat "$build_dir/$h.report"; fi
done
if grep -q "FAILED$" "$summary"; then status=1; fi
echo "built in $build_seconds s; fuzzed ${#harnesses[@]} harnesses in $((SECONDS - fuzz_start)) s ($jobs at a time)" \
  >> "$summary"
sed 's/^/fuzz: /' "$summary"
exit $status
