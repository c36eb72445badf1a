#!/usr/bin/env bash
# Installs what is missing, builds everything and runs the whole test suite.
# Usage: scripts/test.sh   (BUILD_DIR=build by default; MP_WERROR=ON, as CI sets it, makes
# warnings errors; without it the build shares its objects with scripts/demo.sh's)
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR=${BUILD_DIR:-build}
# Optional, each on its own so one that fails to install skips only its tests: python3-torch for
# the interoperability tests (Python torch.load of our weights, numpy reading our npz, our reader
# on Python-written files), chromium for the viewer's browser tests, python3-h5py to write
# fixtures the way users' h5py does. The tests that need one skip with a message when it is absent.
for p in python3-torch chromium python3-h5py; do
  scripts/ensure_packages.sh test "$p" ||
    echo "test: $p not installed; the tests that need it will be skipped"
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
