#!/usr/bin/env bash
# The local runner's command line: every example validates, a bad spec exits 2 naming the field,
# analyze measures a simple-cubic lattice at pi/6, and no temporary files are left behind.
set -euo pipefail
recoat="$1"; examples="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for f in "$examples"/*.json; do "$recoat" validate "$f" > /dev/null; done
echo '{"bed": {"length": -1}}' > "$tmp/bad.json"
set +e; "$recoat" validate "$tmp/bad.json" 2> "$tmp/err"; rc=$?; set -e
[ "$rc" -eq 2 ] || { echo "bad spec: exit $rc, expected 2"; exit 1; }
grep -q "bed.length" "$tmp/err" || { echo "bad spec: error does not name bed.length"; cat "$tmp/err"; exit 1; }
# A duplicate key would silently keep the last value: refused, the second one named by its path.
echo '{"blade": {"speed": 0.01, "gap": 1e-5, "speed": 0.05}}' > "$tmp/dup.json"
set +e; "$recoat" validate "$tmp/dup.json" 2> "$tmp/err"; rc=$?; set -e
[ "$rc" -eq 2 ] || { echo "duplicate key: exit $rc, expected 2"; exit 1; }
grep -q "blade.speed" "$tmp/err" || { echo "duplicate key: error does not name blade.speed"; cat "$tmp/err"; exit 1; }
set +e; "$recoat" frobnicate 2> /dev/null; rc=$?; set -e
[ "$rc" -eq 2 ] || { echo "unknown command: exit $rc"; exit 1; }
# The usage names analyze's defaults: they are the spec schema's metrics defaults.
set +e; "$recoat" 2> "$tmp/usage"; set -e
/usr/bin/python3 - "$tmp/usage" "$examples/../schemas/recoating-spec.schema.json" <<'PY'
import json, re, sys
said = re.search(r"default: the spec's ([^,]+), ([^,]+), ([^)]+)\)", open(sys.argv[1]).read())
assert said, "the usage does not name analyze's defaults"
m = json.load(open(sys.argv[2]))["properties"]["metrics"]["properties"]
want = [m[k]["default"] for k in ("ray_spacing", "profile_cell", "bin_size")]
assert [float(x) for x in said.groups()] == want, (said.groups(), want)
PY
# 8 x 4 x 3 spheres of d = 50 um on a simple cubic lattice: Phi_t0 = pi/6 = 0.5236.
/usr/bin/python3 - "$tmp/lattice.csv" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    f.write("x,y,z,r\n")
    for k in range(3):
        for j in range(4):
            for i in range(8):
                f.write(f"{25e-6 + 50e-6 * i},{25e-6 + 50e-6 * j},{25e-6 + 50e-6 * k},{25e-6}\n")
PY
"$recoat" analyze "$tmp/lattice.csv" --nominal-thickness 150e-6 --window 0:400e-6,0:200e-6 --profile-cell 50e-6 -o "$tmp/out" > /dev/null
/usr/bin/python3 - "$tmp/out/metrics.json" <<'PY'
import json, math, sys
m = json.load(open(sys.argv[1]))
phi = m["packing_fraction_nominal"]["mean"]
assert abs(phi - math.pi / 6) < 1e-6, phi
assert m["layer_height"]["std"] < 1e-12, m["layer_height"]
assert m["particles"]["total"] == 96
PY
# The metric's resolution flags (issue 19), on the lattice with one top sphere taken out: a
# profile cell of one sphere sees the hole, a cell of four does not; bins of one sphere column
# see it more than bins of four; coarse rays miss the apexes; bad values name the flag.
grep -v "^0.00017500000000000003,2.5e-05,0.000125," "$tmp/lattice.csv" > "$tmp/holed.csv"
[ "$(wc -l < "$tmp/holed.csv")" = 96 ] || { echo "holed lattice: expected 95 spheres"; exit 1; }
for v in "cell50 --profile-cell 50e-6" "cell200 --profile-cell 200e-6" "bin50 --bin-size 50e-6" \
         "bin200 --bin-size 200e-6" "ray20 --ray-spacing 20e-6 --profile-cell 100e-6" \
         "ray2 --ray-spacing 2e-6 --profile-cell 100e-6"; do
  set -- $v
  "$recoat" analyze "$tmp/holed.csv" --nominal-thickness 150e-6 --window 0:400e-6,0:200e-6 "${@:2}" -o "$tmp/$1" > /dev/null
done
/usr/bin/python3 - "$tmp" <<'PY'
import json, sys
m = {k: json.load(open(f"{sys.argv[1]}/{k}/metrics.json")) for k in ("cell50", "cell200", "bin50", "bin200", "ray20", "ray2")}
h = lambda k: m[k]["layer_height"]
assert h("cell50")["std"] > 1e-6 and h("cell200")["std"] < 1e-12, (h("cell50"), h("cell200"))
assert m["bin50"]["packing_fraction"]["std"] > 2 * m["bin200"]["packing_fraction"]["std"] > 0, (m["bin50"], m["bin200"])
assert h("ray20")["mean"] < h("ray2")["mean"] - 1e-6, (h("ray20"), h("ray2"))
PY
for bad in "--profile-cell 0" "--bin-size -1e-4" "--ray-spacing abc" "--profile-cell 1"; do
  set -- $bad
  if err=$("$recoat" analyze "$tmp/holed.csv" --nominal-thickness 150e-6 --window 0:400e-6,0:200e-6 "$1" "$2" -o "$tmp/bad" 2>&1); then
    echo "analyze accepted $bad"; exit 1
  fi
  case "$err" in *"$1 = $2"*"allowed: a length in metres"*) ;; *) echo "analyze $bad: unclear error: $err"; exit 1 ;; esac
done
# A resolution that does not tile the window is refused by its flag before any measuring.
if err=$("$recoat" analyze "$tmp/holed.csv" --nominal-thickness 150e-6 --window 0:400e-6,0:200e-6 --profile-cell 30e-6 -o "$tmp/bad" 2>&1); then
  echo "analyze accepted a 30 um profile cell on a 400 um window"; exit 1
fi
case "$err" in *"--profile-cell = 3e-05"*"dividing the window (0.0004 m x 0.0002 m) into whole cells"*) ;; *) echo "analyze: unclear error: $err"; exit 1 ;; esac
[ -z "$(find "$tmp/out" -name '.*.tmp')" ] || { echo "temporary files left behind"; exit 1; }
echo "runner CLI checks passed"
# The custom kind end to end: a head-on collision rebounds at e_eff = 0.472 (model.md section 3).
"$recoat" run "$examples/custom-collision.json" -o "$tmp/collision" > /dev/null 2>&1
/usr/bin/python3 - "$tmp/collision" <<'PY'
import json, sys, h5py
d = sys.argv[1]
diag = json.load(open(f"{d}/diagnostics.json"))
assert diag["frames"][0]["time"] == 0 and len(diag["frames"]) == 21, len(diag["frames"])
with h5py.File(f"{d}/trajectory.h5") as h:
    steps = sorted(h["particles"])
    last = h["particles"][steps[-1]]
    v = last["velocity"][()]
    ids = list(last["id"][()])
    rel = v[ids.index(2), 0] - v[ids.index(1), 0]
e = rel / 0.01
assert abs(e - 0.472) < 0.003, e
PY
echo "custom kind check passed"
# Ctrl-C during a run: exit 130 and no result files at all (results are renamed into place last).
"$recoat" run "$examples/quick.json" -o "$tmp/interrupted" --threads 1 > /dev/null 2>&1 &
pid=$!
sleep 3
kill -INT "$pid"
set +e; wait "$pid"; rc=$?; set -e
[ "$rc" -eq 130 ] || { echo "interrupted run: exit $rc, expected 130"; exit 1; }
[ -z "$(ls -A "$tmp/interrupted" 2>/dev/null)" ] || { echo "interrupted run left files:"; ls -la "$tmp/interrupted"; exit 1; }
echo "interrupt check passed"
# The packing kind: the profile integrated over height holds exactly the particles' volume above
# the substrate.
"$recoat" run "$examples/packing.json" -o "$tmp/packing" --threads 1 > /dev/null 2>&1
/usr/bin/python3 - "$tmp/packing" <<'PY'
import csv, json, math, sys
d = sys.argv[1]
m = json.load(open(f"{d}/metrics.json"))
assert 0.3 < m["bulk_packing_fraction"] < 0.74, m["bulk_packing_fraction"]
volume = 0.0
for row in csv.DictReader(open(f"{d}/particles.csv")):
    r, z = float(row["r"]), float(row["z"])
    volume += 4 / 3 * math.pi * r ** 3
    if z < r:  # the part pressed into the substrate (adhesive overlap) lies below every bin
        h = r - z
        volume -= math.pi * h * h * (3 * r - h) / 3
area = 0.8e-3 * 0.8e-3
integral = sum(b["packing_fraction"] * (b["z_max"] - b["z_min"]) * area for b in m["profile"])
assert abs(integral / volume - 1) < 1e-6, (integral, volume)
assert all(0 <= b["packing_fraction"] < 0.74 for b in m["profile"])
PY
echo "packing kind check passed"
# --checkpoint-seconds takes a positive number of seconds; anything else is named and refused
# before any work (exit 2).
for bad in 0 -5 abc 1e99; do
  set +e; "$recoat" run "$examples/quick.json" -o "$tmp/never" --checkpoint "$tmp/c" --checkpoint-seconds "$bad" 2> "$tmp/err"; rc=$?; set -e
  [ "$rc" -eq 2 ] || { echo "--checkpoint-seconds $bad: exit $rc, expected 2"; exit 1; }
  grep -q -- "--checkpoint-seconds" "$tmp/err" || { echo "--checkpoint-seconds $bad: not named"; cat "$tmp/err"; exit 1; }
  [ ! -e "$tmp/never" ] && [ ! -e "$tmp/c" ] || { echo "--checkpoint-seconds $bad: left files"; exit 1; }
done
echo "checkpoint flag check passed"
# --checkpoint: Ctrl-C in the spread keeps a checkpoint; the same command again continues from it
# and ends with the very particles of a run never interrupted.
cat > "$tmp/tiny.json" <<'JSON'
{"kind": "recoating", "powder": {"particles": 500, "seed": 3}, "blade": {"speed": 0.005},
 "bed": {"length": 0.6e-3, "width": 0.2e-3, "nominal_thickness": 100e-6, "reservoir_length": 0.6e-3, "overflow_length": 0.3e-3},
 "metrics": {"window": {"x0": 0.1e-3, "x1": 0.5e-3}}}
JSON
"$recoat" run "$tmp/tiny.json" -o "$tmp/straight" --threads 1 > /dev/null 2>&1
"$recoat" run "$tmp/tiny.json" -o "$tmp/resumed" --threads 1 --checkpoint "$tmp/tiny.ckpt" --checkpoint-seconds 1000 > "$tmp/log1" 2>&1 &
pid=$!
for _ in $(seq 1 600); do grep -q "spread" "$tmp/log1" 2>/dev/null && break; sleep 0.05; done
sleep 0.5
kill -INT "$pid"
set +e; wait "$pid"; rc=$?; set -e
[ "$rc" -eq 130 ] || { echo "checkpointed run: exit $rc, expected 130"; cat "$tmp/log1"; exit 1; }
[ -s "$tmp/tiny.ckpt" ] || { echo "Ctrl-C left no checkpoint"; exit 1; }
"$recoat" run "$tmp/tiny.json" -o "$tmp/resumed" --threads 1 --checkpoint "$tmp/tiny.ckpt" > "$tmp/log2" 2>&1
grep -q "continued from a checkpoint" "$tmp/log2" || { echo "the second run did not continue:"; cat "$tmp/log2"; exit 1; }
cmp -s "$tmp/straight/particles.csv" "$tmp/resumed/particles.csv" || { echo "resumed run ends elsewhere than the straight one"; exit 1; }
echo "checkpoint resume check passed"
