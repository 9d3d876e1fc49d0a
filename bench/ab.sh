#!/usr/bin/env bash
# A/B timing on a VM whose speed drifts: runs two single-threaded settle_bench binaries at the
# same time, one per core, swapping the cores every round, so both see the same host
# conditions. Runs one after the other on this 2-core VM differed by up to 2x (its speed
# modes); side by side, the two cores themselves can differ by 10 % for minutes, which the
# swap cancels: use an even number of rounds and compare the mean ratio.
#
#   bash bench/ab.sh BENCH_A BENCH_B [ROUNDS] -- SETTLE_BENCH_ARGS...
#   bash bench/ab.sh /tmp/old/settle_bench build/bench/settle_bench 4 -- --particles 20000 --warmup 3000 --steps 1000 --repeat 3
#
# Prints per round the ns per particle-step and force seconds of each, then the mean ratio B/A.
# Only for 1-thread runs: two 2-thread runs side by side would share the cores.
set -euo pipefail
[ $# -ge 3 ] || { sed -n 2,12p "$0"; exit 2; }
a=$1 b=$2; shift 2
rounds=4
if [ "$1" != "--" ]; then rounds=$1; shift; fi
[ "${1:-}" = "--" ] && shift
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
field() { grep -o "\"$1\": [0-9.]*" "$2" | head -1 | awk '{print $2}'; }
ratios=()
for ((r = 1; r <= rounds; ++r)); do
  ca=$(((r + 1) % 2)) cb=$((r % 2))
  OMP_NUM_THREADS=1 taskset -c "$ca" "$a" --threads 1 "$@" >"$tmp/a" 2>&1 &
  pa=$!
  OMP_NUM_THREADS=1 taskset -c "$cb" "$b" --threads 1 "$@" >"$tmp/b" 2>&1 &
  pb=$!
  wait "$pa" "$pb"
  na=$(field ns_per_particle_step "$tmp/a") nb=$(field ns_per_particle_step "$tmp/b")
  echo "round $r: A $na ns (forces $(field forces "$tmp/a") s, core $ca)  B $nb ns (forces $(field forces "$tmp/b") s, core $cb)"
  ratios+=("$(awk -v a="$na" -v b="$nb" 'BEGIN { print b / a }')")
done
printf '%s\n' "${ratios[@]}" | awk '{ s += $1; n++ } END { printf "B/A mean %.3f over %d rounds\n", s / n, n }'
