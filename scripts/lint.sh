#!/usr/bin/env bash
# clang-tidy (Debian 12's clang-tidy-14) with the checked-in .clang-tidy over every C++ source
# of the build's compilation database (build/compile_commands.json, written by every configure
# of scripts/build.sh), our headers with them (.clang-tidy's HeaderFilterRegex); generated
# protobuf code and third-party headers are not checked. Any warning fails, with the file, the
# line and the check. CI runs it after the tests (.ci/run).
#
# Usage: scripts/lint.sh [BUILD_DIR] [FILE_REGEX]  (default build, every source of the tree;
# e.g. scripts/lint.sh build 'agent/learning/' checks one folder). JOBS: default nproc.
# The output goes to BUILD_DIR/lint.log too.
set -euo pipefail
cd "$(dirname "$0")/.."
src="$PWD"
build="${1:-build}"
files="${2:-}"
JOBS="${JOBS:-$(nproc)}"
run_clang_tidy="$(command -v run-clang-tidy-14 || true)"
if [ -z "$run_clang_tidy" ] || ! command -v clang-tidy-14 >/dev/null; then
  echo "scripts/lint.sh needs clang-tidy-14 and run-clang-tidy-14 (Debian: apt-get install clang-tidy-14)"
  exit 1
fi
if [ ! -f "$build/compile_commands.json" ]; then
  echo "no $build/compile_commands.json: configure the build first (scripts/build.sh)"
  exit 1
fi

# The sources of the tree, not those generated into a build folder inside it (run-clang-tidy
# matches these as Python regular expressions against each entry's absolute path).
pattern="^$src/(?!build[^/]*/)${files}"
log="$build/lint.log"
finding='(warning|error): .*\[[a-z0-9.,-]+\]$'
start=$SECONDS
echo "clang-tidy over $(grep -c '"file"' "$build/compile_commands.json") compile commands of $build (sources matching ${files:-everything}), $JOBS at a time"
# run-clang-tidy colours its output; the log and CI want plain text. A header's finding is
# reported by every source that includes it: each is shown once.
set +e
"$run_clang_tidy" -clang-tidy-binary "$(command -v clang-tidy-14)" -p "$build" -j "$JOBS" -quiet \
  "$pattern" 2>&1 | sed -u 's/\x1b\[[0-9;]*m//g' | tee "$log" |
  grep --line-buffered -E "$finding" | awk '!seen[$0]++ { print; fflush() }'
status=${PIPESTATUS[0]}
set -e
findings="$({ grep -E "$finding" "$log" || true; } | sort -u | wc -l)"
elapsed=$((SECONDS - start))
if [ "$status" -ne 0 ] || [ "$findings" -ne 0 ]; then
  echo "clang-tidy: $findings finding(s) in $((elapsed / 60))m$((elapsed % 60))s; each names its check;"
  echo "fix the code (a NOLINT(check) needs a comment that says why); the whole output is $log"
  exit 1
fi
echo "clang-tidy: no findings in $((elapsed / 60))m$((elapsed % 60))s"
