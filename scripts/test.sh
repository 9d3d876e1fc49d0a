#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite (ctest). Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
cd build && ctest --output-on-failure -j 2 --timeout 600
