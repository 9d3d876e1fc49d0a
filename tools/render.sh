#!/usr/bin/env bash
# Runs tools/render.py in ParaView's pvbatch: on this display if there is one, else on a private
# Xvfb (Debian's xvfb) that this script starts and stops. `recoat render DIR` calls it.
#   bash tools/render.sh RESULT_DIR [WIDTH HEIGHT]
# Debian's pvbatch 5.11 sometimes fails to open a display that is up ("bad X server
# connection", about 1 run in 3 here while both cores were busy, and three in a row once in CI
# beside a long background run): it is tried five times, a little longer apart each time.
set -euo pipefail
script="$(dirname "$0")/render.py"
command -v pvbatch >/dev/null || { echo "render: skipped: ParaView's pvbatch is not installed (apt-get install paraview python3-paraview xvfb)" >&2; exit 4; }
xvfb=""
# A private Xvfb, (re)started: -displayfd makes Xvfb pick a free display and write its number
# once it accepts connections.
start_xvfb() {
  [ -n "$xvfb" ] && { kill "$xvfb" 2>/dev/null || true; wait "$xvfb" 2>/dev/null || true; }
  fifo=$(mktemp -u); mkfifo "$fifo"
  Xvfb -displayfd 3 -screen 0 2560x1440x24 -nolisten tcp 3>"$fifo" >/dev/null 2>&1 &
  xvfb=$!
  read -r display < "$fifo"
  rm -f "$fifo"
  export DISPLAY=":$display"
}
if [ -z "${DISPLAY:-}" ]; then
  command -v Xvfb >/dev/null || { echo "render: skipped: no display and no Xvfb (apt-get install xvfb)" >&2; exit 4; }
  trap 'kill "$xvfb" 2>/dev/null || true' EXIT
  start_xvfb
fi
log=$(mktemp)
for attempt in 1 2 3 4 5; do
  if pvbatch "$script" "$@" > "$log" 2>&1; then grep '^wrote' "$log"; rm -f "$log"; exit 0; fi
  grep -q 'bad X server connection' "$log" || break
  echo "render: pvbatch could not open display $DISPLAY (attempt $attempt of 5)" >&2
  [ "$attempt" -lt 5 ] && sleep "$attempt"
  # Five failures in a row on one private display were seen under load (two tests and a long
  # run on two cores): the next attempt gets a fresh server. So were five in a row on a display
  # that was given (DISPLAY=:0 in a fresh-check root beside a study, 2026-12-22): from the third
  # attempt on, a private server replaces it where Xvfb is installed.
  if [ "$attempt" -lt 5 ]; then
    if [ -n "$xvfb" ]; then start_xvfb
    elif [ "$attempt" -ge 2 ] && command -v Xvfb >/dev/null; then
      trap 'kill "$xvfb" 2>/dev/null || true' EXIT
      start_xvfb
    fi
  fi
done
grep -v '^ *[0-9]* *0x' "$log" >&2 || true
rm -f "$log"
exit 1
