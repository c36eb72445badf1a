#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors, and runs the whole test suite.
# Usage: scripts/test.sh   (BUILD_DIR=build by default)
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR=${BUILD_DIR:-build}
scripts/setup.sh -DMP_WERROR=ON
cd "$BUILD_DIR"
ctest -j"$(nproc)" --output-on-failure --timeout 600
