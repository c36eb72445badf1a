#!/usr/bin/env bash
# Runs the libFuzzer targets of tests/fuzz (docs/style.md §12) on their seed corpus, each for
# SECONDS, and prints executions, coverage and findings per target. A finding (crash, leak,
# sanitizer report, exception other than mp::Error, timeout or out-of-memory) is saved under
# build-fuzz/findings/ and makes the script fail; fix the bug, then keep the input as
# tests/fuzz/corpus/<target>/regression_<what> so every later run replays it.
# Usage: scripts/fuzz.sh [TARGET|all] [SECONDS]   (default: all, 60 s each)
#   FUZZ_JOBS=N runs N targets at once (default 1); BUILD_DIR=build-fuzz.
#   FUZZ_RUNS=N: N executions from seed 1 instead of SECONDS, the same inputs on every machine
#   (CI: a budget that cannot find something new on one run and not the next).
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=${1:-all}
SECONDS_EACH=${2:-60}
BUILD_DIR=${BUILD_DIR:-build-fuzz}
JOBS=${FUZZ_JOBS:-1}

scripts/ensure_packages.sh fuzz clang libfuzzer-14-dev llvm-14

mapfile -t all < <(sed -n 's/^mp_fuzz(\([a-z_]*\) .*/\1/p' tests/fuzz/CMakeLists.txt)
if [ "$TARGET" = all ]; then
  targets=("${all[@]}")
elif printf '%s\n' "${all[@]}" | grep -qx "$TARGET"; then
  targets=("$TARGET")
else
  echo "error: fuzz: no target '$TARGET'; targets: ${all[*]}" >&2
  exit 2
fi

[ -f "$BUILD_DIR/CMakeCache.txt" ] || cmake --preset fuzz -B "$BUILD_DIR" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-/usr/bin/llvm-symbolizer-14}
mkdir -p "$BUILD_DIR/findings" "$BUILD_DIR/fuzz-logs"

run_one() {
  local t=$1 work="$BUILD_DIR/fuzz-corpus/$1" log="$BUILD_DIR/fuzz-logs/$1.log"
  mkdir -p "$work"
  # New inputs go to the work corpus (the first folder), never into the tree's seeds.
  local budget=(-max_total_time="$SECONDS_EACH")
  [ -n "${FUZZ_RUNS:-}" ] && budget=(-runs="$FUZZ_RUNS" -seed=1)
  "$BUILD_DIR/fuzz/fuzz_$t" "${budget[@]}" -timeout=10 -rss_limit_mb=4096 \
    -print_final_stats=1 -artifact_prefix="$BUILD_DIR/findings/$t-" "$work" "tests/fuzz/corpus/$t" \
    >"$log" 2>&1
}

failed=()
pids=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=("$!:$t")
  if [ ${#pids[@]} -ge "$JOBS" ]; then
    entry=${pids[0]}
    pids=("${pids[@]:1}")
    wait "${entry%%:*}" || failed+=("${entry#*:}")
  fi
done
for entry in "${pids[@]}"; do wait "${entry%%:*}" || failed+=("${entry#*:}"); done

printf '%-14s %8s %12s %9s %6s %7s  %s\n' target seconds executions "exec/s" cov corpus result
for t in "${targets[@]}"; do
  log="$BUILD_DIR/fuzz-logs/$t.log"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
  corpus=$(find "$BUILD_DIR/fuzz-corpus/$t" "tests/fuzz/corpus/$t" -type f | wc -l)
  result=ok
  if printf '%s\n' "${failed[@]}" | grep -qx "$t"; then
    result="FINDING: $(grep -m1 -E '^==[0-9]+==ERROR|^fuzz:|runtime error|^SUMMARY' "$log" || echo see log) ($log)"
  fi
  printf '%-14s %8s %12s %9s %6s %7s  %s\n' "$t" "${FUZZ_RUNS:+runs}${FUZZ_RUNS:-$SECONDS_EACH}" "${execs:-?}" "${rate:-?}" \
    "${cov:-?}" "$corpus" "$result"
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "error: fuzz: findings in ${failed[*]}; inputs under $BUILD_DIR/findings/" >&2
  exit 1
fi
