#!/usr/bin/env bash
# Load on the job service while jobs run: wrk (Debian's) on GET /v1/jobs/{id} and /v1/health,
# DURATION seconds each (default 30), 2 threads and CONNECTIONS connections (default 10, wrk's), with
# a stream of tiny jobs keeping the worker busy. Prints wrk's latency distribution; fails on
# any socket error or non-2xx answer. Needs a build (bash scripts/build.sh).
#   bash bench/load.sh [DURATION] [CONNECTIONS]
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${1:-30}
connections=${2:-10}
command -v wrk >/dev/null || apt-get install -y -q wrk
data=$(mktemp -d)
trap 'kill "$server" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$data"' EXIT
OMP_WAIT_POLICY=PASSIVE ./build/server/recoat-server --port 0 --port-file "$data/port" --data "$data" \
  --job-threads 1 --max-queue 1000 2> "$data/server.log" &
server=$!
for _ in $(seq 100); do [ -s "$data/port" ] && break; sleep 0.1; done
url="http://127.0.0.1:$(cat "$data/port")"
submit() { curl -sf -H 'Content-Type: application/json' --data-binary @tests/server/tiny.json "$url/v1/jobs"; }
id=$(submit | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
for _ in $(seq 40); do submit > /dev/null; done  # ~80 s of work: jobs run throughout
report() {  # wrk's summary with the non-2xx count; any error fails
  local out; out=$(wrk -t2 -c"$connections" -d"${duration}s" --latency "$1")
  echo "$out"
  if grep -qE 'Socket errors|Non-2xx' <<< "$out"; then echo "load.sh: errors on $1" >&2; exit 1; fi
}
echo "== GET /v1/jobs/$id while jobs run ($(date -u +%FT%TZ))"
report "$url/v1/jobs/$id"
echo "== GET /v1/health while jobs run"
report "$url/v1/health"
curl -sf "$url/v1/health" | python3 -c 'import json,sys; h=json.load(sys.stdin); print("after the load: running", h["running"], "queued", h["queued"])'
