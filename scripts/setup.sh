#!/usr/bin/env bash
# Installs the Debian packages hyperfit needs (only those missing), then configures and builds
# into build/. Idempotent: a second run with nothing changed takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libmujoco-dev libeigen3-dev libosmesa6-dev
          libgtest-dev libbenchmark-dev liborocos-kdl-dev nlohmann-json3-dev libyaml-cpp-dev
          liblodepng-dev libcli11-dev ffmpeg python3)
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

build=${HYPERFIT_BUILD_DIR:-build}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release ${HYPERFIT_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$build" -j"$(nproc)" 2>&1 | grep -E "error|warning|Error" || true
test -x "$build/hyperfit" || { echo "setup: build failed" >&2; exit 1; }
