#!/usr/bin/env bash
# Installs the Debian packages hyperfit needs (only those missing), then configures and builds
# into build/. Idempotent: a second run with nothing changed takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libmujoco-dev libeigen3-dev libosmesa6-dev
          libgtest-dev libbenchmark-dev liborocos-kdl-dev nlohmann-json3-dev libyaml-cpp-dev
          liblodepng-dev libcli11-dev ffmpeg python3 libopenmpi-dev openmpi-bin
          pybind11-dev python3-dev python3-numpy python3-scipy python3-pytest python3-matplotlib
          chromium)
# clang and its sanitizer/libFuzzer runtimes only when fuzzing (scripts/fuzz.sh sets this)
if [ "${HYPERFIT_FUZZ_PACKAGES:-0}" = 1 ]; then
  packages+=(clang-14 libclang-rt-14-dev)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# packages only (scripts/fuzz.sh configures its own build)
[ "${HYPERFIT_SETUP_PACKAGES_ONLY:-0}" = 1 ] && exit 0

build=${HYPERFIT_BUILD_DIR:-build}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release ${HYPERFIT_CMAKE_ARGS:-} >/dev/null
fi
if ! cmake --build "$build" -j"$(nproc)" > "$build/build.log" 2>&1; then
  grep -E "error|Error" "$build/build.log" | head -n 40 >&2
  echo "setup: build failed (see $build/build.log)" >&2
  exit 1
fi
grep -E "warning:" "$build/build.log" | head -n 20 || true
