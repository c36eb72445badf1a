#!/usr/bin/env bash
# Rewrites the seed corpus tests/fuzz/corpus/<target>/ from fixtures: our writers
# (fuzz_write_seeds), numpy and PyTorch (make_corpus.py, Debian's python3-numpy/python3-torch) and
# the shipped configs. Findings are kept: corpus/<target>/regression_* files are never removed.
# Usage: tests/fuzz/make_corpus.sh [BUILD_DIR]   (default build-fuzz; any build with MP_FUZZ=ON)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD_DIR=${1:-build-fuzz}
corpus=tests/fuzz/corpus
find "$corpus" -type f ! -name 'regression_*' -delete 2>/dev/null || true
cmake --build "$BUILD_DIR" --target fuzz_write_seeds >/dev/null
"$BUILD_DIR/fuzz/fuzz_write_seeds" "$corpus"
/usr/bin/python3 tests/fuzz/make_corpus.py "$corpus"
for f in configs/*.toml; do
  { echo "physics.kp_angular=2500.0"; cat "$f"; } >"$corpus/config/configs_$(basename "$f")"
done
find "$corpus" -type f | sed 's|/[^/]*$||' | sort | uniq -c
