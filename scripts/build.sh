#!/usr/bin/env bash
# Configures and builds (Release, warnings as errors) into ./build.
#
#   scripts/build.sh                 every target (tests, benchmarks and tools included)
#   scripts/build.sh TARGET...       only these targets and what they need, e.g.
#                                    `scripts/build.sh pong-server bootstrap-agent` (the main job)
#
# UNITY_BUILD=1 compiles each target's sources a few at a time as one file (CMake's
# CMAKE_UNITY_BUILD): a first build takes about half the CPU time, a rebuild after an edit
# recompiles the edited file's whole group; scripts/demo.sh and CI build that way. Without it
# (or UNITY_BUILD=0) the build is file by file; a tree switches when the variable does.
#
# The compiler's output goes to build/build.log; the terminal shows one short progress line
# (redrawn in place on a terminal; on a pipe, e.g. in CI, a line per 10%). On failure it prints
# the log's first error with its context and the log's last lines, and exits with the build's
# status. BUILD_VERBOSE=1 prints the whole output instead.
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS="$(nproc)"
UNITY=OFF
[ "${UNITY_BUILD:-0}" = 1 ] && UNITY=ON
LOG=build/build.log
TARGETS=()
for target in "$@"; do TARGETS+=(--target "$target"); done
# CPU time of a first build, in core-minutes: measured 9 (7m42s user + 1m15s system, GCC 12 on
# Debian 12), rounded up for the link steps that run alone. The estimate divides it by the cores.
CORE_MINUTES=10

if [ "${BUILD_VERBOSE:-0}" = 1 ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD="$UNITY"
  exec cmake --build build -j"$JOBS" "${TARGETS[@]}"
fi

# Prints the log's first error with some context and the log's last lines (CI shows only this).
show_failure() {
  echo "build failed (status $1); the whole log is $LOG"
  local first total end
  first="$(grep -n -m1 -E 'error:|Error:|CMake Error|undefined reference' "$LOG" | cut -d: -f1 || true)"
  total="$(wc -l <"$LOG")"
  if [ -z "$first" ]; then
    echo "---- last lines of the log ----"
    tail -n 40 "$LOG"
    return
  fi
  end=$((first + 30 < total ? first + 30 : total))
  echo "---- first error, log line $first ----"
  sed -n "$((first > 3 ? first - 3 : 1)),${end}p" "$LOG"
  if [ "$end" -lt "$total" ]; then
    echo "---- last lines of the log ----"
    tail -n $((total - end < 25 ? total - end : 25)) "$LOG"
  fi
}

# Reads the build's output and prints its progress: Makefiles print "[ 42%] ...", Ninja
# "[17/120] ...".
show_progress() {
  local line head percent last=-10 start=$SECONDS elapsed tty=0
  [ -t 1 ] && tty=1
  while IFS= read -r line; do
    [[ "$line" =~ ^\[\ *([0-9]+)%\] ]] || [[ "$line" =~ ^\[([0-9]+)/([0-9]+)\] ]] || continue
    if [ -n "${BASH_REMATCH[2]:-}" ] && [ "${BASH_REMATCH[2]}" -gt 0 ]; then
      percent=$((100 * BASH_REMATCH[1] / BASH_REMATCH[2]))
    else
      percent=${BASH_REMATCH[1]}
    fi
    # Make counts each target of `--target A --target B` from 0 to 100% in turn.
    [ "$percent" -lt "$last" ] && last=-10
    elapsed=$((SECONDS - start))
    head="$(printf '  %3d%%  %dm%02ds' "$percent" $((elapsed / 60)) $((elapsed % 60)))"
    if [ "$tty" = 1 ]; then
      printf '\r%s' "$head"
    elif [ "$percent" -ge $((last + 10)) ]; then
      echo "$head"
      last=$((percent / 10 * 10))
    fi
  done
  if [ "$tty" = 1 ]; then printf '\r%40s\r' ''; fi
}

mkdir -p build
if [ "$#" -gt 0 ]; then
  echo "building $* (log: $LOG)"
elif [ -f build/CMakeCache.txt ] && [ -x build/server/pong-server ]; then
  echo "building what changed since the last build (log: $LOG)"
else
  echo "building (about $(((CORE_MINUTES + JOBS - 1) / JOBS)) minutes on $JOBS cores; log: $LOG)"
fi
start=$SECONDS
if ! cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD="$UNITY" >"$LOG" 2>&1; then
  show_failure 1
  exit 1
fi
status=0
cmake --build build -j"$JOBS" "${TARGETS[@]}" 2>&1 | tee -a "$LOG" | show_progress || status=${PIPESTATUS[0]}
if [ "$status" -ne 0 ]; then
  show_failure "$status"
  exit "$status"
fi
elapsed=$((SECONDS - start))
printf 'built in %dm%02ds\n' $((elapsed / 60)) $((elapsed % 60))
