#!/usr/bin/env bash
# Configures and builds recoat (Release) into ./build. Uses both cores.
set -euo pipefail
cd "$(dirname "$0")/.."
# With ParaView asked for, a pvbatch that cannot be found fails the configure step instead of
# skipping the ParaView check (always passed, so an earlier build's cache does not decide).
require_paraview=OFF; [ "${RECOAT_WITH_PARAVIEW:-0}" = 1 ] && require_paraview=ON
cmake -S . -B build -DCMAKE_BUILD_TYPE="${RECOAT_BUILD_TYPE:-Release}" \
  -DRECOAT_REQUIRE_PARAVIEW="$require_paraview" >/dev/null
cmake --build build -j "${RECOAT_JOBS:-2}"
