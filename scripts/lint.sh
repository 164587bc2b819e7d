#!/usr/bin/env bash
# clang-tidy (Debian 12's clang-tidy-14) with the checked-in .clang-tidy over every C++ source
# of a build's compilation database (BUILD_DIR/compile_commands.json, written by every
# configure of scripts/build.sh: libraries, tools, tests and benchmarks), and our headers with
# them; generated protobuf code and third-party headers are not checked. Left out: tests/fuzz,
# the libFuzzer targets, which only the Clang build of scripts/sanitize.sh compiles, so a
# release build's database does not hold them. Any finding fails,
# with the file, the line and the check; the last line says what the pass took (wall time,
# CPU time, jobs, machine load). CI runs it beside the tests (LINT_BESIDE=1 of scripts/test.sh).
#
# The sources are checked in units of up to LINT_UNIT_SIZE (default 32) sources of one
# top-level part of the tree (agent/, server/, tests/, ...; scripts/lint_units.py): clang-tidy
# spends most of a lone source's time parsing and matching the standard library, GoogleTest,
# Boost and the generated protobuf headers, which a unit parses and matches once for all its
# sources. A unit that does not compile as one (two sources defining one name in anonymous
# namespaces) is split and its parts checked again, the sources with the errors apart, until
# each part compiles (its own findings are not kept: clang-tidy drops findings across a unit with
# an error), and the output says so; no source is left out. LINT_UNIT_SIZE=1 checks each source alone with the
# build's own command. A unity build's database (CMAKE_UNITY_BUILD, as CI builds) names CMake's
# generated batches: their sources are checked, with the batch's flags.
#
# Usage: scripts/lint.sh [BUILD_DIR] [FILE_REGEX]  (default build, every source of the tree;
# e.g. scripts/lint.sh build 'agent/learning/' checks one folder). JOBS: default nproc.
# The whole output goes to BUILD_DIR/lint.log.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
if ! command -v clang-tidy-14 >/dev/null; then
  echo "scripts/lint.sh needs clang-tidy-14 (Debian: apt-get install clang-tidy-14)"
  exit 1
fi
if [ ! -f "$build/compile_commands.json" ]; then
  echo "no $build/compile_commands.json: configure the build first (scripts/build.sh)"
  exit 1
fi
exec python3 scripts/lint_units.py --src . --build "$build" --files "${2:-}" \
  --jobs "${JOBS:-$(nproc)}" --unit-size "${LINT_UNIT_SIZE:-32}" --log "$build/lint.log"
