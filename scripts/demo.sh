#!/usr/bin/env bash
# The main job on embedded defaults: setup, generated motions, IMU synthesis and a dataset
# summary (it grows with each capability). Output under demo/ (or $1).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
OUT=${1:-demo}
build/mobileposer demo --out "$OUT"
