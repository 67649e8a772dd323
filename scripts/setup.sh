#!/usr/bin/env bash
# Installs what is missing (Debian 12 packages, as root), then configures and builds caldera.
#   CALDERA_SANITIZE=1  build with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/
#   CALDERA_BUILD_DIR   build directory (default build/, or build-asan/ when sanitizing)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(g++ make cmake pkg-config libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
          libgtest-dev libbenchmark-dev libhdf5-dev libsqlite3-dev sqlite3 python3-numpy python3-h5py python3-matplotlib)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: these Debian packages are missing and installing them needs root: ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

sanitize=${CALDERA_SANITIZE:-0}
if [[ $sanitize == 1 ]]; then
  build=${CALDERA_BUILD_DIR:-build-asan}
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCALDERA_SANITIZE=ON -DCALDERA_BUILD_TESTS=ON -DCALDERA_BUILD_BENCH=ON >/dev/null
else
  build=${CALDERA_BUILD_DIR:-build}
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCALDERA_SANITIZE=OFF -DCALDERA_BUILD_TESTS=ON \
    -DCALDERA_BUILD_BENCH=ON >/dev/null
fi
cmake --build "$build" -j "$(nproc)" >/dev/null
echo "$build"
