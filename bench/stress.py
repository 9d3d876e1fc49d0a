#!/usr/bin/env python3
"""Stability under stress (issue 5, item 4): each case completes with sane metrics or stops with
a clear error; never a NaN in a result.

usage: stress.py RECOAT SPEC OUTDIR [--threads 2]
Writes OUTDIR/stress.json and prints a table. The time-step sweep climbs until the first failure.
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402


def merge(base, changes):
    s = copy.deepcopy(base)
    for path, value in changes.items():
        node = s
        keys = path.split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return s


def sane(m):
    phi, z = m["packing_fraction"]["mean"], m["layer_height"]["mean"]
    values = [phi, m["packing_fraction"]["std"], z, m["layer_height"]["std"]]
    return all(math.isfinite(v) for v in values) and 0 <= phi <= 0.74 and z >= 0


def run(recoat, spec, outdir, name, threads):
    d = os.path.join(outdir, "runs", name.replace(" ", "_").replace("/", "-"))
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "spec.json")
    json.dump(spec, open(path, "w"), indent=1)
    t0 = time.time()
    r = subprocess.run([recoat, "run", path, "-o", d, "--threads", str(threads)], capture_output=True, text=True)
    row = {"case": name, "exit": r.returncode, "wall_time": round(time.time() - t0, 1)}
    if r.returncode == 0:
        m = json.load(open(os.path.join(d, "metrics.json")))
        row.update(outcome="completed" if sane(m) else "INSANE METRICS", phi=m["packing_fraction"]["mean"],
                   t_over_t0=m["layer_height"]["mean_over_nominal"], lost=m["particles"]["lost"],
                   peak_overlap=m["run"]["peak_relative_overlap"], warnings=m.get("warnings", []))
    else:
        lines = [l for l in r.stderr.strip().splitlines() if l and not l.startswith("progress")]
        row.update(outcome={2: "refused (invalid spec)", 3: "stopped by a guard"}.get(r.returncode, f"error {r.returncode}"),
                   message=" ".join(lines[-3:])[:400],
                   wrote_results=os.path.exists(os.path.join(d, "metrics.json")))
    print(f"{name:45s} {row['outcome']:24s} " + (f"Phi {row['phi']:.3f} t/t0 {row['t_over_t0']:.2f} lost {row['lost']} overlap {row['peak_overlap']:.2f}"
                                                if r.returncode == 0 else row.get("message", "")[:160]), flush=True)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("recoat")
    ap.add_argument("spec")
    ap.add_argument("outdir")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    base = json.load(open(a.spec))
    rows = []
    for f in [0.3, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0]:
        row = run(a.recoat, merge(base, {"numerics.time_step_factor": f, "numerics.allow_unsafe_time_step": True}),
                  a.outdir, f"time step factor {f}", a.threads)
        rows.append(row)
        if row["exit"] != 0:
            break
    g0 = 1e-4
    cases = {
        "surface energy 4 gamma_0, k_N scaled": {"contact.surface_energy": 4 * g0},
        "surface energy 16 gamma_0, k_N scaled": {"contact.surface_energy": 16 * g0},
        "surface energy 16 gamma_0, k_N fixed 0.05": {"contact.surface_energy": 16 * g0, "contact.stiffness": 0.05},
        "blade speed 200 mm/s": {"blade.speed": 0.2},
        "size ratio 1:5 (10-50 um)": {"powder.size_distribution.min_diameter": 10e-6,
                                       "powder.size_distribution.max_diameter": 50e-6,
                                       "powder.size_distribution.sigma": 0.5},
        "zero friction": {"contact.friction": 0.0},
        "restitution 0.01": {"contact.restitution": 0.01},
        "restitution 0.99": {"contact.restitution": 0.99},
        "blade gap 0, layer 30 um < d_max": {"blade.gap": 0.0, "bed.nominal_thickness": 30e-6},
        "time step 10x the bound, no override": {"numerics.time_step_factor": 2.0},
    }
    for name, changes in cases.items():
        rows.append(run(a.recoat, merge(base, changes), a.outdir, name, a.threads))
    json.dump({"scene": base.get("name"), "cases": rows}, open(os.path.join(a.outdir, "stress.json"), "w"), indent=2)
    print(summarize.stress_table({"scene": base.get("name"), "cases": rows}))
    bad = [r for r in rows if r["outcome"] == "INSANE METRICS" or r.get("wrote_results")]
    if bad:
        raise SystemExit(f"stress: {len(bad)} case(s) returned garbage or left results after a failure")


if __name__ == "__main__":
    main()
