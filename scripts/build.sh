#!/usr/bin/env bash
# Installs what is missing, then configures and builds the toolkit.
#   scripts/build.sh [--sanitize] [--build-dir DIR] [--target T]...
# Release by default; --sanitize builds with ASan+UBSan (-O1 -g1) into
# build-asan/. Without --target everything is built (libraries, the `ilc`
# command, tests, examples, benchmarks). Build progress goes to stderr;
# the last line on stdout is the build folder.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir="$root/build"
extra=()
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    # -O1 -g1: line tables keep the sanitizer reports readable; the
    # template-heavy sources compile in less time and memory than at -O2 -g.
    --sanitize) build_dir="$root/build-asan"; extra+=(-DILC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DILC_BUILD_BENCHMARKS=OFF) ;;
    --build-dir) build_dir="$2"; shift ;;
    --target) targets+=(--target "$2"); shift ;;
    *) echo "build.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
bash "$root/scripts/setup.sh" >&2
export OPENBLAS_NUM_THREADS=1
# ccache, when installed, keeps rebuilds of unchanged sources short.
if command -v ccache >/dev/null 2>&1; then
  extra+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
echo "build: configuring $build_dir" >&2
cmake -S "$root" -B "$build_dir" "${extra[@]}" >/dev/null
echo "build: compiling ${targets[*]:-everything} ($(nproc) jobs)" >&2
cmake --build "$build_dir" -j"$(nproc)" "${targets[@]}" >&2
echo "$build_dir"
