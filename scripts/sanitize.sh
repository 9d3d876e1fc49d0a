#!/usr/bin/env bash
# Builds the engine's GoogleTest suite with AddressSanitizer and UBSan (gcc, Release flags plus
# -fsanitize=address,undefined; build-sanitize/) and runs it once. Any sanitizer report fails
# the test that triggered it (halt_on_error). Not part of CI: measured on this 2-core machine
# (2026-12-16), the build takes 7 min and the process tests run 10-50 times slower than in
# Release (Recoating.SmallBedGivesPlausibleLayerAndLosesNothing: over 20 min; 23 s in Release).
# Of the other 81 tests, 80 passed with no sanitizer report; CoulombSpring.RotationKeeps...
# fails its 4e-16 relative tolerance (2e-15 under the sanitizers' code generation: a
# floating-point bound that holds for the Release build's instructions only).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Release -DRECOAT_SANITIZE=ON \
  -DRECOAT_BUILD_BENCH=OFF -DRECOAT_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build-sanitize -j "${RECOAT_JOBS:-2}" --target recoat_engine_tests
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cd build-sanitize
rc=0
ctest -L engine -j 2 --output-on-failure || rc=$?
reports=$(grep -cE 'runtime error|ERROR: (Address|Leak)Sanitizer' Testing/Temporary/LastTest.log || true)
echo "sanitize.sh: engine suite under ASan+UBSan: ctest exit code $rc, $reports sanitizer reports"
exit "$rc"
