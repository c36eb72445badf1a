#!/usr/bin/env bash
# The main job on generated data: setup, motions, IMU synthesis, training of the four modules
# (configs/quick.toml), evaluation on held-out motions and a physics-refined BVH. Output under
# demo/ (or $1); a few minutes on a laptop CPU.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_TARGETS=mobileposer scripts/setup.sh  # the binary only; scripts/test.sh builds the rest
OUT=${1:-demo}
build/mobileposer demo --out "$OUT"
