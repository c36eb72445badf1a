#!/usr/bin/env bash
# Builds with AddressSanitizer + UndefinedBehaviorSanitizer and runs test suites under them
# (docs/style.md §12). Any report fails the suite that triggered it.
# Usage: scripts/sanitize.sh [CTEST_REGEX]   (default: every suite)
#   PRESET=fuzz (default; clang, shares its build with scripts/fuzz.sh) or PRESET=sanitize (gcc).
set -euo pipefail
cd "$(dirname "$0")/.."
REGEX=${1:-}
PRESET=${PRESET:-fuzz}
BUILD_DIR=${BUILD_DIR:-build-$PRESET}

if [ "$PRESET" = fuzz ]; then
  scripts/ensure_packages.sh sanitize clang libfuzzer-14-dev llvm-14
  export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-/usr/bin/llvm-symbolizer-14}
fi

[ -f "$BUILD_DIR/CMakeCache.txt" ] || cmake --preset "$PRESET" -B "$BUILD_DIR" >/dev/null
if [ -z "$REGEX" ]; then
  targets=(all)
else
  # Only what the chosen suites run: their test executables and the CLI the e2e parts start.
  mapfile -t targets < <(ctest --test-dir "$BUILD_DIR" -N -R "$REGEX" 2>/dev/null |
    sed -n 's/^ *Test *#[0-9]*: *\([a-z0-9_]*\)$/\1_tests/p')
  [ ${#targets[@]} -gt 0 ] || { echo "error: sanitize: no suite matches '$REGEX'" >&2; exit 2; }
  targets+=(mobileposer)
fi
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${targets[@]}"
args=(--test-dir "$BUILD_DIR" -j"$(nproc)" --output-on-failure --timeout 1200)
[ -n "$REGEX" ] && args+=(-R "$REGEX")
ctest "${args[@]}"
