#!/usr/bin/env bash
# Installs the Debian packages the toolkit needs (only those missing) and
# makes single-threaded OpenBLAS the BLAS/LAPACK in use.
# Idempotent; run as root (or with sudo available) on Debian 12.
set -euo pipefail

packages=(
  cmake g++ make pkg-config git
  libeigen3-dev coinor-libipopt-dev libnlopt-cxx-dev libsuitesparse-dev
  libceres-dev libbenchmark-dev libgtest-dev libgmock-dev
  libopenblas0-serial libopenblas-serial-dev
  libyaml-cpp-dev libyaml-dev libcli11-dev nlohmann-json3-dev libmatio-dev
  gnuplot-nox python3-numpy python3-scipy zlib1g-dev ccache
  clang libclang-rt-dev
  python3-dev python3-pybind11 pybind11-dev python3-distributed python3-pytest
  python3-matplotlib python3-yaml
)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get update -qq
  as_root apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi

# libceres-dev pulls in ATLAS; point the BLAS and LAPACK alternatives at the
# single-threaded OpenBLAS (CHOLMOD slows down with threaded BLAS).
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  target=/usr/lib/$arch/openblas-serial/$lib
  if [ -e "$target" ]; then
    current=$(update-alternatives --query "$lib-$arch" 2>/dev/null | awk '/^Value:/{print $2}')
    if [ "$current" != "$target" ]; then
      as_root update-alternatives --set "$lib-$arch" "$target" >/dev/null
      echo "setup: $lib -> $target"
    fi
  fi
done
