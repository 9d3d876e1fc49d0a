#!/bin/bash
# Runs a command in the foreground while the study runs (nice 19) beside it, and logs the interval in
# results/foreground.csv: the study's physics is unaffected (its runs are deterministic), but the wall
# times of runs that overlap such an interval are not clean, and report.py leaves them out of
# wall-time comparisons (results/sleep.md).
#     bash studies/meier2019/beside.sh "what" CMD [ARGS...]
set -u
log="$(dirname "$0")/results/foreground.csv"
what="$1"; shift
[ -f "$log" ] || echo "start,end,what" > "$log"
start=$(date -u +%Y-%m-%dT%H:%M:%SZ)
"$@"; rc=$?
echo "$start,$(date -u +%Y-%m-%dT%H:%M:%SZ),\"${what//\"/}\"" >> "$log"
exit $rc
