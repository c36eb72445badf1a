#!/usr/bin/env bash
# Installs what is missing, builds everything and runs the whole test suite.
# Usage: scripts/test.sh   (BUILD_DIR=build by default; MP_WERROR=ON, as CI sets it, makes
# warnings errors; without it the build shares its objects with scripts/demo.sh's)
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR=${BUILD_DIR:-build}
# Optional interoperability tests (Python torch.load of our weights, numpy reading our npz, our
# reader on Python-written files) need Debian's python3-torch; they are skipped without it.
if ! dpkg-query -W -f='${Status}' python3-torch 2>/dev/null | grep -q "install ok installed"; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-torch >/dev/null; } ||
    echo "test: python3-torch not installed; interoperability tests will be skipped"
fi
# Browser tests (viewer) need Debian's chromium; python3-h5py writes fixtures the way users' h5py
# does. Both are optional: the tests that need them skip with a message when absent.
for p in chromium python3-h5py; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "$p" >/dev/null; } ||
      echo "test: $p not installed; the tests that need it will be skipped"
  fi
done
# Pinned npm packages (web/package-lock.json): three.js, playwright-core, onnxruntime-node. The
# ONNX Runtime package's install script downloads extras from elsewhere; its CPU library ships
# inside the package, so the script is skipped.
if command -v npm >/dev/null 2>&1; then
  (cd web && ONNXRUNTIME_NODE_INSTALL=skip npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null) ||
    echo "test: npm ci in web/ failed; ONNX Runtime and browser tests will be skipped"
fi
scripts/setup.sh -DMP_WERROR="${MP_WERROR:-OFF}"
cd "$BUILD_DIR"
ctest -j"$(nproc)" --output-on-failure --timeout 600
