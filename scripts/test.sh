#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite (ctest). Exits non-zero on any failure.
# It installs ParaView too and opens every result file in it; RECOAT_WITH_PARAVIEW=0 skips that.
# Then it builds the libFuzzer targets with clang and runs each for RECOAT_FUZZ_SECONDS (60)
# from its seed corpus (scripts/fuzz.sh); RECOAT_WITH_FUZZ=0 skips that. It installs Slurm and
# munge for the Slurm executor's tests (a one-node cluster on localhost, as root);
# RECOAT_WITH_SLURM=0 skips those tests (they say so), otherwise a missing Slurm fails them.
set -euo pipefail
cd "$(dirname "$0")/.."
export RECOAT_WITH_PARAVIEW=${RECOAT_WITH_PARAVIEW:-1}
export RECOAT_WITH_FUZZ=${RECOAT_WITH_FUZZ:-1}
export RECOAT_WITH_SLURM=${RECOAT_WITH_SLURM:-1}
export RECOAT_REQUIRE_SLURM=$RECOAT_WITH_SLURM
t0=$SECONDS
bash scripts/setup.sh
t1=$SECONDS
bash scripts/build.sh
t2=$SECONDS
rc=0
(cd build && ctest --output-on-failure -j 2 --timeout 600) || rc=$?
# ctest shows a passing test's output only in its log: name the ParaView check's outcome here.
grep -hE '^ParaView (opens|check skipped)' build/Testing/Temporary/LastTest.log 2>/dev/null | sed 's/^/test.sh: runner.results: /' || true
grep -h '^skipped (' build/Testing/Temporary/LastTest.log 2>/dev/null | sed 's/^/test.sh: /' || true
t3=$SECONDS
fuzz_rc=0
if [ "$RECOAT_WITH_FUZZ" = 1 ]; then bash scripts/fuzz.sh || fuzz_rc=$?; fi
echo "test.sh: setup $((t1 - t0)) s, build $((t2 - t1)) s, tests $((t3 - t2)) s, fuzzing $((SECONDS - t3)) s;" \
     "ctest exit code $rc, fuzz exit code $fuzz_rc"
[ "$rc" = 0 ] && [ "$fuzz_rc" = 0 ]
