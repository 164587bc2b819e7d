#!/usr/bin/env bash
# Fresh Debian 12 machine -> packages, build, every test (unit, networked, Python, conformance).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== Installing the Debian packages (scripts/install-deps.sh) =="
scripts/install-deps.sh
echo "== Building (scripts/build.sh) =="
scripts/build.sh
echo "== Running every test (ctest) =="
ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 600
