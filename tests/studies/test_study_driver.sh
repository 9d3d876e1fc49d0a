#!/usr/bin/env bash
# studies/meier2019/study.py end to end on the tiny specs: the tier-1 sweep (4 surface energies x
# 3 seeds) and the bulk-packing sweep (a packing kind, the same 12) through a real recoat-server
# and recoat-client sweep; every run saved with its
# particles as it lands; then, as on a new machine (no server data), the same command submits
# nothing and rebuilds the same table from the committed runs alone.
set -euo pipefail
build=$1 root=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
study=(/usr/bin/python3 "$root/studies/meier2019/study.py" run --build "$build" --base "$root/tests/server/tiny.json"
       --deep-bed "$root/tests/studies/tiny-deep-bed.json" --results "$tmp/results" --only reference,bulk-packing)
"${study[@]}" --data "$tmp/data1" > "$tmp/first.log" 2>&1 || { cat "$tmp/first.log"; exit 1; }
/usr/bin/python3 - "$tmp/results" <<'PY'
import csv, gzip, json, os, sys
res = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(res, "reference.csv"))))
assert len(rows) == 12 and all(r["state"] == "succeeded" for r in rows), rows
bulk = list(csv.DictReader(open(os.path.join(res, "bulk-packing.csv"))))
assert len(bulk) == 12 and all(r["state"] == "succeeded" for r in bulk), bulk
runs = sorted(os.listdir(os.path.join(res, "runs")))
assert sorted(r["spec_sha256"] for r in rows + bulk) == runs, (runs, [r["spec_sha256"] for r in rows + bulk])
bulk_by = {}
for r in bulk:
    d = os.path.join(res, "runs", r["spec_sha256"])
    m = json.load(open(os.path.join(d, "metrics.json")))
    spec = json.load(open(os.path.join(d, "spec.json")))
    # Adhesion with rolling resistance (the default law) settles 150 particles as loose as ~0.3 at 4 gamma_0.
    assert spec["kind"] == "packing" and 0.2 < m["bulk_packing_fraction"] < 0.7, m
    bulk_by[(spec.get("contact", {}).get("surface_energy"), spec.get("powder", {}).get("seed"))] = m["bulk_packing_fraction"]
    assert len(gzip.open(os.path.join(d, "particles.csv.gz"), "rt").read().splitlines()) == 151
# Each seed's bed settles denser without adhesion than at 4 gamma_0 (the paper's 62 % against 54 %).
assert all(bulk_by[(0.0, s)] > bulk_by[(4e-4, s)] for s in (1, 2, 3)), bulk_by
for sha in (r["spec_sha256"] for r in rows):
    d = os.path.join(res, "runs", sha)
    m = json.load(open(os.path.join(d, "metrics.json")))
    spec = json.load(open(os.path.join(d, "spec.json")))
    lines = gzip.open(os.path.join(d, "particles.csv.gz"), "rt").read().splitlines()
    # particles.csv holds the bed (the overflow pit left out): every particle of the layer is there.
    assert lines[0] == "id,x,y,z,r" and m["particles"]["in_layer"] <= len(lines) - 1 <= m["particles"]["total"], (sha, len(lines), m["particles"])
    row = next(r for r in rows if r["spec_sha256"] == sha)
    assert float(row["contact.surface_energy"]) == spec["contact"]["surface_energy"], (row, spec)
    assert float(row["packing_fraction.mean"]) == m["packing_fraction"]["mean"]
print("first run: 24 runs saved")
PY
# `list` says what is left: nothing of the two sweeps run, and of one never run its 4 runs, timed at
# the rates of the 12 recoating runs kept.
lst=(/usr/bin/python3 "$root/studies/meier2019/study.py" list --build "$build" --base "$root/tests/server/tiny.json"
     --deep-bed "$root/tests/studies/tiny-deep-bed.json" --results "$tmp/results")
"${lst[@]}" --only reference,bulk-packing | tail -1 | grep -qx "study: 0 runs left" || { "${lst[@]}" --only reference,bulk-packing; exit 1; }
left=$("${lst[@]}" --only reference,friction-1.5x | tail -1)
[[ "$left" =~ ^study:\ 4\ runs\ left,\ about\ ([0-9.]+)\ (min|h)\ of\ one\ worker.*of\ the\ 12\ recoating\ runs ]] &&
  [ "${BASH_REMATCH[1]}" != "0.0" ] || { echo "list: $left"; exit 1; }
# --first puts the named sweeps ahead of RUN_FIRST's order, in the order named; an unknown name is refused.
order=$("${lst[@]}" --only reference,friction-1.5x,bulk-packing --first bulk-packing,friction-1.5x | awk '$1 == "tier" {print $3}' | paste -sd,)
[ "$order" = "bulk-packing,friction-1.5x,reference" ] || { echo "--first order: $order"; exit 1; }
if "${lst[@]}" --first no-such-sweep > "$tmp/first.out" 2>&1 || ! grep -q "no-such-sweep" "$tmp/first.out"; then
  cat "$tmp/first.out"; exit 1
fi
# A sweep whose combinations another sweep has already run (same spec but its name) copies them in
# under its own name and hash instead of running them again; nothing else is copied.
/usr/bin/python3 - "$root/studies/meier2019" "$tmp/results" "$root/tests/server/tiny.json" <<'PY'
import hashlib, json, os, shutil, sys
here, res, tiny = sys.argv[1:4]
sys.path.insert(0, here)
import study
study.RUNS = os.path.join(res, "runs")
before = set(os.listdir(study.RUNS))
base = json.load(open(tiny))
base["name"] = "meier2019-copy-check"
base.pop("description", None)
vary = [("contact.surface_energy", study.gammas(study.GAMMAS)), ("powder.seed", "1,2,3,4")]  # seed 4 was never run
assert study.reuse_runs(base, vary) == 12
new = set(os.listdir(study.RUNS)) - before
assert len(new) == 12, new
for sha in new:
    text = open(os.path.join(study.RUNS, sha, "spec.json")).read()
    assert hashlib.sha256(text.encode()).hexdigest() == sha and json.loads(text)["name"] == "meier2019-copy-check"
    assert json.load(open(os.path.join(study.RUNS, sha, "job.json")))["copied_from"] in before
assert study.reuse_runs(base, vary) == 0  # already there
for sha in new:
    shutil.rmtree(os.path.join(study.RUNS, sha))
# A wall field that names the value it would copy is the same physics: gamma_B = 0 and mu_W = the
# particles' (default) friction are the reference at gamma 0, and only there.
walls = dict(base, name="meier2019-walls-check", blade=dict(base["blade"], surface_energy=0.0), substrate={"friction": 0.4})
assert study.CONTACT_DEFAULTS["friction"] == 0.4 and "friction" not in base.get("contact", {})
assert study.reuse_runs(walls, vary) == 3
new = set(os.listdir(study.RUNS)) - before
assert sorted(json.load(open(os.path.join(study.RUNS, sha, "spec.json")))["powder"]["seed"] for sha in new) == [1, 2, 3]
assert all(json.load(open(os.path.join(study.RUNS, sha, "spec.json")))["contact"]["surface_energy"] == 0 for sha in new)
for sha in new:
    shutil.rmtree(os.path.join(study.RUNS, sha))
print("reuse: 12 runs copied under the new sweep's name, the never-run seed left to run; wall fields that repeat the copied value: 3")
PY
# pin_defaults.py (a recoating default changed; first, sleeping): a kept recoating run that does not
# name sleeping gets `enabled: false` in its spec and moves to that spec's hash; packing runs and runs
# that name it stay; a second pass moves nothing. Then two nested fields at once, one of them named
# by a run already, which keeps its own value and gains the other.
/usr/bin/python3 - "$root/studies/meier2019" "$tmp/results" "$tmp/pin" <<'PY'
import hashlib, json, os, shutil, subprocess, sys
here, res, pin = sys.argv[1:4]
shutil.copytree(os.path.join(res, "runs"), os.path.join(pin, "runs"))
runs = os.path.join(pin, "runs")
kind = {sha: json.load(open(os.path.join(runs, sha, "spec.json"))).get("kind", "recoating") for sha in os.listdir(runs)}
assert list(kind.values()).count("recoating") == 12 and list(kind.values()).count("packing") == 12, kind
named = next(sha for sha, k in kind.items() if k == "recoating")  # one that names sleeping already stays
spec = json.load(open(os.path.join(runs, named, "spec.json")))
assert "sleep" not in spec.get("numerics", {}), spec
spec.setdefault("numerics", {})["sleep"] = {"enabled": True}
sys.path.insert(0, here)
import study
os.rename(os.path.join(runs, named), os.path.join(runs, study.spec_hash(spec)))
named = study.spec_hash(spec)
open(os.path.join(runs, named, "spec.json"), "w", encoding="utf-8").write(study.canonical(spec))
# A copy study.py had not finished (SHA.part) is not a run: left as it is.
shutil.copytree(os.path.join(runs, named), os.path.join(runs, named + ".part"))
pin_sleep = [sys.executable, os.path.join(here, "pin_defaults.py"), "--set", "numerics.sleep.enabled=false", "--results", pin]
out = subprocess.run(pin_sleep, capture_output=True, text=True, check=True).stdout
assert out.splitlines()[-1] == "pin_defaults: 11 runs moved", out
after = set(os.listdir(runs))
assert len(after) == 25 and named in after and named + ".part" in after and {s for s, k in kind.items() if k == "packing"} <= after, after
for sha in after - {named + ".part"}:
    text = open(os.path.join(runs, sha, "spec.json")).read()
    assert hashlib.sha256(text.encode()).hexdigest() == sha, sha
    s = json.loads(text)
    if s.get("kind", "recoating") == "recoating" and sha != named:
        assert s["numerics"]["sleep"] == {"enabled": False}, s
        job = json.load(open(os.path.join(runs, sha, "job.json")))
        assert job["spec_hash"] == sha and job["submitted_spec_hash"] in kind, job
out = subprocess.run(pin_sleep, capture_output=True, text=True, check=True).stdout
assert out.splitlines()[-1] == "pin_defaults: 0 runs moved" and set(os.listdir(runs)) == after, out
spec = json.load(open(os.path.join(runs, named, "spec.json")))
spec.setdefault("contact", {})["rolling"] = {"law": "spring"}
spring = study.spec_hash(spec)
os.rename(os.path.join(runs, named), os.path.join(runs, spring))
open(os.path.join(runs, spring, "spec.json"), "w", encoding="utf-8").write(study.canonical(spec))
pin_two = [sys.executable, os.path.join(here, "pin_defaults.py"), "--set", 'contact.rolling.law="none"',
           "--set", "blade.thickness=0.0002", "--results", pin]
out = subprocess.run(pin_two, capture_output=True, text=True, check=True).stdout
assert out.splitlines()[-1] == "pin_defaults: 12 runs moved", out
for sha in set(os.listdir(runs)) - {named + ".part"}:
    s = json.load(open(os.path.join(runs, sha, "spec.json")))
    if s.get("kind", "recoating") == "recoating":
        law = "spring" if s["numerics"]["sleep"] == {"enabled": True} else "none"
        assert s["contact"]["rolling"]["law"] == law and s["blade"]["thickness"] == 0.0002, s
# --kind packing pins the packing runs too (their contact law's default changed as well), and only them now.
pin_packing = pin_two[:4] + ["--kind", "packing", "--results", pin]
out = subprocess.run(pin_packing, capture_output=True, text=True, check=True).stdout
assert out.splitlines()[-1] == "pin_defaults: 12 runs moved", out
laws = [json.load(open(os.path.join(runs, sha, "spec.json"))) for sha in set(os.listdir(runs)) - {named + ".part"}]
assert sorted(s.get("kind", "recoating") for s in laws if s["contact"]["rolling"]["law"] == "none") == ["packing"] * 12 + ["recoating"] * 11
assert all("blade" not in s for s in laws if s.get("kind") == "packing"), laws
bad = subprocess.run([sys.executable, os.path.join(here, "pin_defaults.py"), "--set", "contact.rolling.law=none", "--results", pin],
                     capture_output=True, text=True)
assert bad.returncode == 2 and "contact.rolling.law" in bad.stderr and "not JSON" in bad.stderr, bad.stderr
print("pin_defaults: 11 recoating runs re-keyed for sleeping, then 12 for two nested fields, then 12 packing runs with --kind packing; named fields kept")
PY
# The report rebuilds its tables and figures from the saved runs alone. A figure left from an
# earlier base whose runs are not in (the tiny study has no substrate runs) is removed; a folder of
# frozen figures beside them is kept.
mkdir -p "$tmp/figures/frozen"
echo stale > "$tmp/figures/substrate.png"
echo frozen > "$tmp/figures/frozen/substrate.png"
/usr/bin/python3 "$root/studies/meier2019/report.py" --results "$tmp/results" --figures "$tmp/figures" \
  --base "$root/tests/server/tiny.json" --deep-bed "$root/tests/studies/tiny-deep-bed.json" > "$tmp/report.log" 2>&1 \
  || { cat "$tmp/report.log"; exit 1; }
/usr/bin/python3 - "$tmp/results" "$tmp/figures" <<'PY'
import csv, os, statistics, sys
res, figs = sys.argv[1:3]
rows = list(csv.DictReader(open(os.path.join(res, "all-runs.csv"))))
assert len(rows) == 24 and {r["sweep"] for r in rows} == {"reference", "bulk-packing"}, [r["sweep"] for r in rows]
table = open(os.path.join(res, "statements.md")).read().splitlines()
# The gamma 0 <Phi_t> row is the mean and seed std of the three gamma 0 runs of the CSV.
phi0 = [float(r["packing_fraction.mean"]) for r in rows if r["sweep"] == "reference" and float(r["contact.surface_energy"]) == 0.0]
assert len(phi0) == 3, phi0
row = next(l for l in table if l.startswith("| <Phi_t>, gamma 0 "))
want = f"{statistics.mean(phi0):.3f} +- {statistics.stdev(phi0):.3f} (3 seeds)"
assert want in row, (want, row)
assert sum(1 for l in table if l.startswith("| ")) > 30, len(table)
# The deep-bed row is the bulk packing of the three gamma 0 packing runs.
bulk0 = [float(r["bulk_packing_fraction"]) for r in rows if r["sweep"] == "bulk-packing" and float(r["contact.surface_energy"]) == 0.0]
row = next(l for l in table if l.startswith("| bulk packing after settling (deep bed, middle half), gamma 0 "))
want = f"{statistics.mean(bulk0):.3f} +- {statistics.stdev(bulk0):.3f} (3 seeds)"
assert len(bulk0) == 3 and want in row, (want, row)
assert os.path.exists(os.path.join(res, "sensitivity.md"))
assert os.path.getsize(os.path.join(figs, "reference.png")) > 10000
assert not os.path.exists(os.path.join(figs, "substrate.png")) and os.path.exists(os.path.join(figs, "frozen", "substrate.png"))
print("report: all-runs.csv, statements.md and the reference figure rebuilt from the runs; a stale figure removed")
PY
# A run the engine read at other resolutions than the study's (saved before its metrics said
# which, or before a default changed) is re-measured from its kept particles, once: the numbers
# the engine writes at the study's, kept in results/remeasured.json.
cp -r "$tmp/results" "$tmp/old"
/usr/bin/python3 - "$tmp/old" <<'PY'
import json, os, sys
runs = os.path.join(sys.argv[1], "runs")
for sha in sorted(os.listdir(runs)):
    path = os.path.join(runs, sha, "metrics.json")
    m = json.load(open(path))
    if "resolution" in m:
        want = {"bare": m.pop("bare_substrate_fraction"), "t": m["layer_height"]["mean_over_nominal"],
                "phi": m["packing_fraction"]["mean"], "phi_std": m["packing_fraction"]["std"]}
        json.dump({"sha": sha, **want}, open(os.path.join(sys.argv[1], "stripped"), "w"))
        del m["resolution"]
        m["layer_height"]["mean_over_nominal"] = m["packing_fraction"]["mean"] = 0.0  # as if read otherwise
        json.dump(m, open(path, "w"))
        break
PY
report=(/usr/bin/python3 "$root/studies/meier2019/report.py" --results "$tmp/old" --figures "$tmp/figures-old"
        --base "$root/tests/server/tiny.json" --deep-bed "$root/tests/studies/tiny-deep-bed.json" --recoat "$build/runner/recoat")
"${report[@]}" > "$tmp/report-old.log" 2>&1 || { cat "$tmp/report-old.log"; exit 1; }
/usr/bin/python3 - "$tmp/old" <<'PY'
import csv, json, os, sys
want = json.load(open(os.path.join(sys.argv[1], "stripped")))
kept = json.load(open(os.path.join(sys.argv[1], "remeasured.json")))
assert list(kept) == [want["sha"]], list(kept)
row = next(r for r in csv.DictReader(open(os.path.join(sys.argv[1], "all-runs.csv"))) if r["spec_sha256"] == want["sha"])
for col, key in (("bare_substrate_fraction", "bare"), ("layer_height.mean_over_nominal", "t"),
                 ("packing_fraction.mean", "phi"), ("packing_fraction.std", "phi_std")):
    assert abs(float(row[col]) - want[key]) < 1e-9, (col, row[col], want[key])
print(f"report: a run read at other resolutions re-measured from its kept particles: t/t0 {row['layer_height.mean_over_nominal']} against {want['t']}")
PY
# ... and once kept, the report needs no runner for it.
/usr/bin/python3 "$root/studies/meier2019/report.py" --results "$tmp/old" --figures "$tmp/figures-old" \
  --base "$root/tests/server/tiny.json" --deep-bed "$root/tests/studies/tiny-deep-bed.json" --recoat "$tmp/no-runner" \
  > "$tmp/report-old2.log" 2>&1 || { cat "$tmp/report-old2.log"; exit 1; }
if grep -q "not re-measured" "$tmp/report-old2.log"; then cat "$tmp/report-old2.log"; exit 1; fi
cp "$tmp/results/reference.csv" "$tmp/first.csv"
rm -rf "$tmp/data1"  # a new machine: the server knows no job
"${study[@]}" --data "$tmp/data2" > "$tmp/second.log" 2>&1 || { cat "$tmp/second.log"; exit 1; }
# (each sweep's client logs to DATA/sweeps/NAME.log; the sweeps run at once)
[ "$(cat "$tmp/data2/sweeps/"*.log | grep -c '^kept ')" = 24 ] || { cat "$tmp/second.log" "$tmp/data2/sweeps/"*.log; echo "not every run was kept"; exit 1; }
if grep -q '"to":"queued"' "$tmp/data2/server.log"; then echo "the resumed study submitted a job"; exit 1; fi
/usr/bin/python3 - "$tmp/first.csv" "$tmp/results/reference.csv" <<'PY'
import csv, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
key = lambda r: r["spec_sha256"]
for x, y in zip(sorted(a, key=key), sorted(b, key=key)):
    for k in ("spec_sha256", "state", "packing_fraction.mean", "layer_height.mean", "contact.surface_energy", "powder.seed"):
        assert float(x[k]) == float(y[k]) if k not in ("spec_sha256", "state") else x[k] == y[k], (k, x[k], y[k])
print("second run: nothing submitted, the same table")
PY
echo "study driver checks passed"
