#!/usr/bin/env bash
# Installs the system packages MobilePoser C++ needs (Debian 12) and builds the project.
# Idempotent: packages already installed are not fetched again; the build is incremental.
# Usage: scripts/setup.sh [extra cmake arguments]   (BUILD_DIR=build, BUILD_TARGETS=all by default)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev libopenblas-dev         # LibTorch CPU; OpenBLAS (reference BLAS is ~12x slower for LSTMs)
  libeigen3-dev libhdf5-dev libzip-dev zlib1g-dev
  libcxxopts-dev libtomlplusplus-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libonnx-dev nlohmann-json3-dev libgloo-dev   # ONNX export, JSON, c10d Gloo headers
  python3-numpy                        # scripts/convert_pickle.py only
  dpkg-dev                             # scripts/package.sh: dpkg-shlibdeps computes the .deb's Depends
  libcpp-httplib-dev libmosquitto-dev mosquitto  # Sensor Logger: HTTP Push, MQTT (+ broker for tests)
)

scripts/ensure_packages.sh setup "${PACKAGES[@]}"

# three.js for `mobileposer view` (pinned in web/package-lock.json); optional, the rest builds
# and runs without it.
if [ ! -f web/node_modules/three/build/three.module.js ]; then
  if command -v npm >/dev/null 2>&1; then
    (cd web && ONNXRUNTIME_NODE_INSTALL=skip npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null) ||
      echo "setup: npm ci in web/ failed; 'mobileposer view' and 'eval --html' need it"
  else
    echo "setup: npm not found; 'mobileposer view' and 'eval --html' need 'cd web && npm ci'"
  fi
fi

BUILD_DIR=${BUILD_DIR:-build}
# BUILD_TARGETS: what to build (default: everything, tests and benchmarks included). The demo
# builds only the binary; the test script builds the rest into the same folder, reusing it.
read -r -a targets <<<"${BUILD_TARGETS:-all}"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${targets[@]}"
echo "setup: built ${targets[*]} in $BUILD_DIR"
