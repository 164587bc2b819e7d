#!/usr/bin/env bash
# The ThreadSafety.AnalysisRuns test: Clang's thread-safety analysis, with the flags the Clang
# build gives our targets, accepts thread_safety_snippet.cc and rejects it with its two
# locking errors (-DP2P_BREAK_LOCKING). Exits 77 (skipped) when there is no Clang.
# Usage: check_thread_safety.sh CLANGXX SOURCE_DIR FLAG...
set -euo pipefail
clangxx="$1"
src="$2"
shift 2
if [ -z "$clangxx" ] || ! command -v "$clangxx" >/dev/null; then
  echo "skipped: no clang++ (Debian: apt-get install clang-14)"
  exit 77
fi
snippet="$src/tests/common/thread_safety_snippet.cc"
compile() { "$clangxx" -std=c++20 -fsyntax-only -I"$src" -I"$src/common/include" "$@" "$snippet"; }

if ! output="$(compile "$@" 2>&1)"; then
  echo "FAIL: the correctly locked snippet does not compile with: $*"
  echo "$output"
  exit 1
fi
if output="$(compile "$@" -DP2P_BREAK_LOCKING 2>&1)"; then
  echo "FAIL: a write without the mutex compiles with: $* (is -Wthread-safety -Werror among them?)"
  exit 1
fi
status=0
for expected in "writing variable 'count_' requires holding mutex 'mutex_' exclusively" \
  "calling function 'AddLocked' requires holding mutex 'mutex_' exclusively"; do
  if ! grep -qF "$expected" <<<"$output"; then
    echo "FAIL: no error \"$expected\""
    status=1
  fi
done
if [ "$status" -ne 0 ]; then
  echo "the compiler said:"
  echo "$output"
  exit 1
fi
echo "ok: $clangxx $* rejects both locking errors and accepts the locked code"
