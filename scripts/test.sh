#!/usr/bin/env bash
# Fresh Debian 12 machine -> packages, build, every test (unit, networked, Python, conformance).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 600
