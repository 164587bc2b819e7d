#!/usr/bin/env bash
# The sanitizer and fuzzing stage (CI runs it after the tests): one Clang build of the whole
# tree with AddressSanitizer and UndefinedBehaviorSanitizer (any error aborts) and libFuzzer's
# coverage instrumentation, in ./build-asan; every ctest test there (the exclusions below say
# why each cannot run under ASan); then each libFuzzer target of tests/fuzz for a fixed time
# over its seed corpus (tests/fuzz/corpus; new inputs go to build-asan/fuzz-corpus).
#
# Environment: FUZZ_SECONDS per target (default 30), JOBS (default nproc). The build's output
# goes to build-asan/build.log (its last lines are printed on failure).
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS="${JOBS:-$(nproc)}"
FUZZ_SECONDS="${FUZZ_SECONDS:-30}"
DIR=build-asan
LOG=$DIR/build.log

# Tests that cannot run under ASan, as one ctest -E regular expression. (The tests that count
# heap allocations run: under ASan their counter hooks the sanitizer's allocator instead of
# interposing malloc, tests/learning/allocation_counter.cc.)
# - downstream_package: builds a project outside the tree against the installed library, which
#   is instrumented here while that project is not linked with the sanitizer runtimes.
# - debian_packages: checks the .deb files CPack makes (their contents and dependencies), not
#   the code; the release build's run covers it.
EXCLUDE='^(downstream_package|debian_packages)$'

stamp() { printf '%dm%02ds' $((SECONDS / 60)) $((SECONDS % 60)); }

echo "== ASan+UBSan build with libFuzzer instrumentation (clang-14, $DIR) =="
mkdir -p "$DIR"
start=$SECONDS
if ! { cmake -S . -B "$DIR" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
         -DCMAKE_CXX_COMPILER=clang++-14 -DPONG_SANITIZE=address,undefined -DPONG_FUZZ=ON &&
       cmake --build "$DIR" -j"$JOBS"; } >"$LOG" 2>&1; then
  echo "sanitizer build failed; the last lines of $LOG:"
  tail -n 40 "$LOG"
  exit 1
fi
echo "built in $((SECONDS - start)) s"

echo "== Every test under ASan+UBSan (ctest in $DIR) =="
start=$SECONDS
# A leak fails the test too; UBSan's reports carry a stack.
export ASAN_OPTIONS="detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1"
ctest --test-dir "$DIR" --output-on-failure -j"$JOBS" --timeout 900 -E "$EXCLUDE"
echo "tests ran in $((SECONDS - start)) s"

echo "== Fuzzing: each target for ${FUZZ_SECONDS} s, side by side =="
start=$SECONDS
targets=(world_service client_reply perception)
pids=()
for target in "${targets[@]}"; do
  mkdir -p "$DIR/fuzz-corpus/$target"
  "$DIR/tests/fuzz/${target}_fuzzer" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
    -artifact_prefix="$DIR/fuzz-corpus/$target-" "$DIR/fuzz-corpus/$target" \
    "tests/fuzz/corpus/$target" >"$DIR/fuzz-corpus/$target.log" 2>&1 &
  pids+=($!)
done
status=0
for i in "${!targets[@]}"; do
  target=${targets[$i]}
  log=$DIR/fuzz-corpus/$target.log
  if wait "${pids[$i]}"; then
    echo "ok: ${target}_fuzzer, $(grep -m1 -oE 'number_of_executed_units: *[0-9]+' "$log" |
      grep -oE '[0-9]+$') inputs"
  else
    echo "FAIL: ${target}_fuzzer (the input that failed is $DIR/fuzz-corpus/$target-*); $log ends:"
    tail -n 60 "$log"
    status=1
  fi
done
echo "fuzzed in $((SECONDS - start)) s; the whole stage took $(stamp)"
exit "$status"
