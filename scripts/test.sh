#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors, and runs the whole test suite.
# Usage: scripts/test.sh   (BUILD_DIR=build by default)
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
scripts/setup.sh -DMP_WERROR=ON
cd "$BUILD_DIR"
ctest -j"$(nproc)" --output-on-failure --timeout 600
