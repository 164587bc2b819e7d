#!/usr/bin/env bash
# Fresh Debian 12 machine -> packages, build, every test (unit, networked, Python, conformance).
#
# LINT_BESIDE=1 (CI, .ci/run): clang-tidy (scripts/lint.sh) also runs over the build, at a lower
# priority, beside the tests, whose networked half mostly waits; the script does not wait for
# it. Its output goes to build/lint-stage.out, then its exit status to build/lint-stage.status.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== Installing the Debian packages (scripts/install-deps.sh) =="
scripts/install-deps.sh
echo "== Building (scripts/build.sh) =="
scripts/build.sh
if [ "${LINT_BESIDE:-0}" = 1 ]; then
  echo "== clang-tidy (scripts/lint.sh) in the background, to build/lint-stage.out =="
  rm -f build/lint-stage.status
  (
    status=0
    nice -n 10 scripts/lint.sh build >build/lint-stage.out 2>&1 || status=$?
    echo "$status" >build/lint-stage.status
  ) &
fi
echo "== Running every test (ctest) =="
ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 600
