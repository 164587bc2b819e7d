#!/usr/bin/env bash
# Configures and builds (Release, warnings as errors) into ./build.
#
#   scripts/build.sh                 every target (tests, benchmarks and tools included)
#   scripts/build.sh TARGET...       only these targets and what they need, e.g.
#                                    `scripts/build.sh pong-server bootstrap-agent` (the main job)
#
# The compiler's output goes to build/build.log; the terminal shows one short progress line
# (redrawn in place on a terminal; on a pipe, e.g. in CI, a line per 10%). On failure it prints
# the log's first error with its context and the log's last lines, and exits with the build's
# status. BUILD_VERBOSE=1 prints the whole output instead.
#
# UNITY_BUILD=1 (CI sets it) configures a unity build (CMake's UNITY_BUILD: each target's
# sources compiled a few at a time as one translation unit), which takes less CPU time from
# scratch but recompiles a whole batch for a change to one of its files; unset, the build
# compiles one file at a time, as an incremental build wants (each run configures one or the
# other).
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS="$(nproc)"
LOG=build/build.log
UNITY=OFF
if [ "${UNITY_BUILD:-0}" = 1 ]; then UNITY=ON; fi
CONFIGURE=(cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD="$UNITY")
TARGETS=()
for target in "$@"; do TARGETS+=(--target "$target"); done
# CPU time of a first build, in core-minutes: measured 9 (7m42s user + 1m15s system, GCC 12 on
# Debian 12), rounded up for the link steps that run alone. The estimate divides it by the cores.
CORE_MINUTES=10

if [ "${BUILD_VERBOSE:-0}" = 1 ]; then
  "${CONFIGURE[@]}"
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
if ! "${CONFIGURE[@]}" >"$LOG" 2>&1; then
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
