#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UBSan over every library) into
# build-fuzz/ and runs each for RECOAT_FUZZ_SECONDS (default 60) from its committed seed corpus
# tests/fuzz/corpus/NAME/. A crash, leak or sanitizer report fails the run and its input is
# kept as build-fuzz/crashes/TARGET-*: once fixed, add it to the corpus.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${RECOAT_FUZZ_SECONDS:-60}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRECOAT_FUZZ=ON \
  -DRECOAT_BUILD_TESTS=OFF -DRECOAT_BUILD_BENCH=OFF -DRECOAT_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build-fuzz -j "${RECOAT_JOBS:-2}" --target fuzz_spec fuzz_particles_csv
mkdir -p build-fuzz/crashes
rc=0
for target in fuzz_spec fuzz_particles_csv; do
  found=$(mktemp -d)  # new inputs stay out of the committed corpus
  log=build-fuzz/$target.log
  if build-fuzz/tests/fuzz/$target -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
       -print_final_stats=1 -artifact_prefix="build-fuzz/crashes/$target-" "$found" "tests/fuzz/corpus/${target#fuzz_}" \
       > "$log" 2>&1; then
    runs=$(grep -m1 -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1)
    echo "fuzz.sh: $target: $runs inputs in $seconds s, $cov, no crash"
  else
    rc=1
    echo "fuzz.sh: $target FAILED; the end of $log:"
    tail -40 "$log"
    ls build-fuzz/crashes/ | sed 's/^/fuzz.sh: crash input: build-fuzz\/crashes\//'
  fi
  rm -rf "$found"
done
exit "$rc"
