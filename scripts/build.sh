#!/usr/bin/env bash
# Configures and builds recoat (Release) into ./build. Uses both cores.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE="${RECOAT_BUILD_TYPE:-Release}" >/dev/null
cmake --build build -j "${RECOAT_JOBS:-2}"
