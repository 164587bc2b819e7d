#!/usr/bin/env bash
# The sanitizer and fuzzing stage (CI runs it after the tests): a Clang build of the whole tree
# with AddressSanitizer and UndefinedBehaviorSanitizer (any error aborts) in ./build-asan and
# every ctest test there but those below (each says why it is left to the release build); then
# the libFuzzer targets of tests/fuzz in ./build-fuzz, each run for a fixed time over its seed
# corpus (tests/fuzz/corpus; new inputs go to build-fuzz/fuzz-corpus). Being Clang builds, both
# compile our code with -Wthread-safety and -Werror (p2p::warnings in CMakeLists.txt): a
# GUARDED_BY field used without its mutex (common/mutex.h) fails the build.
#
# Two trees, because libFuzzer's coverage instrumentation (PONG_FUZZ) is on every target of its
# tree and doubles the cost of the sanitized code (a world's step and render: 2.75x the release
# build's CPU time under ASan+UBSan, 5.75x with the fuzzer's instrumentation too), while the
# fuzz targets need only the libraries they exercise.
#
# Both are unity builds (CMake's UNITY_BUILD: each target's sources compiled a few at a time as
# one translation unit), which halves their compile time (the server and client libraries:
# 133 CPU-s one file at a time, 65 as unity files, 2026-12-24 at load ~30); it also keeps the
# tree free of two files' internal names colliding. The release build (scripts/build.sh)
# compiles one file at a time.
#
# Environment: FUZZ_SECONDS per target (default 30), JOBS (default nproc). Each build's output
# goes to its build.log (its last lines are printed on failure).
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS="${JOBS:-$(nproc)}"
FUZZ_SECONDS="${FUZZ_SECONDS:-30}"
DIR=build-asan
FUZZ_DIR=build-fuzz

# Tests left to the release build, as one ctest -E regular expression (a server test runs once
# per server thread count, its name suffixed .threads1 and .threads2). (The tests that count
# heap allocations run: under ASan their counter hooks the sanitizer's allocator instead of
# interposing malloc, tests/learning/allocation_counter.cc.)
# - downstream_package: builds a project outside the tree against the installed library, which
#   is instrumented here while that project is not linked with the sanitizer runtimes.
# - debian_packages: checks the .deb files CPack makes (their contents and dependencies), not
#   the code; the release build's run covers it.
# - ServerLimits.ASubscriberThatNeverReadsHoldsBoundedMemory: bounds the server's resident
#   memory, which ASan inflates by design (its quarantine keeps up to 256 MB of freed frames
#   resident to catch use-after-free, and shadow memory adds an eighth); the release build's
#   run checks the bound.
# - web_gateway: bounds pong-web's resident memory while a viewer never reads, for the same
#   reason (ASan's quarantine and shadow memory put a healthy gateway at ~340 MB); the release
#   build's run checks it.
# - UnreadReplies.*: bound the server's resident memory while clients never read their
#   replies, for the same reason; the release build's run checks them.
# - python_frames_numpy: test_frames.py, test_vector_env.py and test_row_delta.py once more with
#   the Python client's compiled part off, decoding in numpy; the requests the sanitized
#   pong-server gets are those of python_frames, python_vector_env and python_row_delta, which
#   run here. The release build's run covers the numpy path.
# - python_dataset_experiments: one fig5 experiment recording a dataset per unit and read back
#   with h5py (51 s under ASan, a tenth of the stage's tests); the C++ it runs is checked here by
#   python_datasets (the agent's recording, pong-record, the corrupt and truncated files),
#   DatasetFiles.* and DatasetMerge.* (the writer, the reader and the merge of shards) and the
#   experiment tests. The release build's run covers it whole.
EXCLUDE='^(downstream_package|debian_packages|web_gateway|ServerLimits\.ASubscriberThatNeverReadsHoldsBoundedMemory(\.threads[12])?|UnreadReplies\..*|python_frames_numpy|python_dataset_experiments)$'

stamp() { printf '%dm%02ds' $((SECONDS / 60)) $((SECONDS % 60)); }

# build DIR OPTION... -- TARGET...: configures DIR (clang-14, -O1, unity) with the options, builds
# the targets (all when none), output to DIR/build.log.
build() {
  local dir="$1" log="$1/build.log" options=() targets=()
  shift
  while [ "$#" -gt 0 ] && [ "$1" != "--" ]; do options+=("$1"); shift; done
  [ "$#" -gt 0 ] && shift
  for target in "$@"; do targets+=(--target "$target"); done
  mkdir -p "$dir"
  if ! { cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
           -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_UNITY_BUILD=ON "${options[@]}" &&
         cmake --build "$dir" -j"$JOBS" "${targets[@]}"; } >"$log" 2>&1; then
    echo "build of $dir failed; the last lines of $log:"
    tail -n 40 "$log"
    exit 1
  fi
}

echo "== ASan+UBSan build of the whole tree (clang-14, $DIR) =="
start=$SECONDS
build "$DIR" -DPONG_SANITIZE=address,undefined
echo "built in $((SECONDS - start)) s"

targets=(world_service client_reply perception python_row_runs python_row_delta python_batch_reply
  viewer_command)
# The fuzz tree builds beside the tests, at a lower priority: they leave about a fifth of the 2
# cores idle (networked tests waiting on sockets and servers), about what the build needs.
echo "== libFuzzer targets (clang-14, $FUZZ_DIR), built beside the tests at nice 10 =="
fuzz_start=$SECONDS
(renice -n 10 -p "$BASHPID" >/dev/null && build "$FUZZ_DIR" -DPONG_FUZZ=ON -DP2P_BUILD_TESTS=OFF \
  -- "${targets[@]/%/_fuzzer}" && echo "fuzz targets built in $((SECONDS - fuzz_start)) s") &
fuzz_build=$!
trap 'kill "$fuzz_build" 2>/dev/null || true' EXIT

echo "== The tests under ASan+UBSan (ctest in $DIR, but for the EXCLUDE of scripts/sanitize.sh) =="
start=$SECONDS
# A leak fails the test too (but those of system libraries in scripts/lsan.supp); UBSan's
# reports carry a stack.
export ASAN_OPTIONS="detect_leaks=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp"
export UBSAN_OPTIONS="print_stacktrace=1"
ctest --test-dir "$DIR" --output-on-failure -j"$JOBS" --timeout 900 -E "$EXCLUDE"
echo "tests ran in $((SECONDS - start)) s"

start=$SECONDS
wait "$fuzz_build" || exit 1  # the build printed the end of its log
trap - EXIT
echo "waited $((SECONDS - start)) s for the fuzz targets after the tests"

echo "== Fuzzing: each target for ${FUZZ_SECONDS} s, side by side =="
start=$SECONDS
pids=()
for target in "${targets[@]}"; do
  mkdir -p "$FUZZ_DIR/fuzz-corpus/$target"
  dict=()  # a target's dictionary, where it has one
  [[ -f tests/fuzz/$target.dict ]] && dict=(-dict="tests/fuzz/$target.dict")
  "$FUZZ_DIR/tests/fuzz/${target}_fuzzer" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
    "${dict[@]}" -artifact_prefix="$FUZZ_DIR/fuzz-corpus/$target-" "$FUZZ_DIR/fuzz-corpus/$target" \
    "tests/fuzz/corpus/$target" >"$FUZZ_DIR/fuzz-corpus/$target.log" 2>&1 &
  pids+=($!)
done
status=0
for i in "${!targets[@]}"; do
  target=${targets[$i]}
  log=$FUZZ_DIR/fuzz-corpus/$target.log
  if wait "${pids[$i]}"; then
    echo "ok: ${target}_fuzzer, $(grep -m1 -oE 'number_of_executed_units: *[0-9]+' "$log" |
      grep -oE '[0-9]+$') inputs"
  else
    echo "FAIL: ${target}_fuzzer (the input that failed is $FUZZ_DIR/fuzz-corpus/$target-*); $log ends:"
    tail -n 60 "$log"
    status=1
  fi
done
echo "fuzzed in $((SECONDS - start)) s; the whole stage took $(stamp)"
exit "$status"
