#!/usr/bin/env python3
"""Error against run time (issue 5, item 3) on a recoating scene.

usage: error_study.py RECOAT SPEC OUTDIR [--seeds 1,2,3] [--threads 2] [--variants a,b,...]
A reference run (time step factor 0.05, nothing skipped) per size-distribution seed; then each
variant per seed. For every variant: the mean run time over seeds and, for the mean and std of
Phi_t and of z_int, the mean absolute difference from the same seed's reference, next to the
seed-to-seed spread of the references (the sample std over seeds: the noise floor). Writes
OUTDIR/error-runs.csv (every run), OUTDIR/error-summary.json, OUTDIR/error-pareto.png.
"""
import argparse
import copy
import csv
import json
import os
import re
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402

OFF, ON = {"sleep": {"enabled": False}}, {"sleep": {"enabled": True}}
# name -> (numerics overrides, contact overrides). Each names sleeping, so that a variant means the
# same whatever the recoating default (on since 2026-12-21; "(default)" names the time step's).
VARIANTS = {
    "reference (0.05)": ({"time_step_factor": 0.05, **OFF}, {}),
    "factor 0.1": ({"time_step_factor": 0.1, **OFF}, {}),
    "factor 0.2 (default)": ({"time_step_factor": 0.2, **OFF}, {}),
    "factor 0.3": ({"time_step_factor": 0.3, "allow_unsafe_time_step": True, **OFF}, {}),
    "factor 0.4": ({"time_step_factor": 0.4, "allow_unsafe_time_step": True, **OFF}, {}),
    "0.2 + sleep": ({"time_step_factor": 0.2, **ON}, {}),
    "0.3 + sleep": ({"time_step_factor": 0.3, "allow_unsafe_time_step": True, **ON}, {}),
    "0.2 + Cundall-Strack slip": ({"time_step_factor": 0.2, **OFF}, {"slip_history": "always_increment"}),
}
METRICS = [("phi_mean", "packing_fraction", "mean"), ("phi_std", "packing_fraction", "std"),
           ("z_mean", "layer_height", "mean"), ("z_std", "layer_height", "std")]


def run(recoat, spec, name, seed, threads, out):
    numerics, contact = VARIANTS[name]
    s = copy.deepcopy(spec)
    s.setdefault("powder", {})["seed"] = seed
    s["numerics"] = dict(s.get("numerics", {}), **numerics)
    s["contact"] = dict(s.get("contact", {}), **contact)
    slug = re.sub(r"[^a-z0-9.]+", "-", name.lower()).strip("-")
    d = os.path.join(OUTDIR, "runs", f"{slug}-seed{seed}")
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "spec.json")
    json.dump(s, open(path, "w"), indent=1)
    r = subprocess.run([recoat, "run", path, "-o", d, "--threads", str(threads)], capture_output=True, text=True)
    row = {"variant": name, "seed": seed, "exit": r.returncode}
    if r.returncode == 0:
        m = json.load(open(os.path.join(d, "metrics.json")))
        row.update(wall_time=m["run"]["wall_time"], steps=m["run"]["steps"], time_step=m["run"]["time_step"],
                   lost=m["particles"]["lost"], **{k: m[a][b] for k, a, b in METRICS})
    else:
        row["error"] = (r.stderr.strip().splitlines() or [""])[-1]
    out.append(row)
    print(f"{name:28s} seed {seed}: " + (f"{row['wall_time']:.1f} s, Phi {row['phi_mean']:.4f} +- {row['phi_std']:.4f}, "
                                         f"z {row['z_mean']*1e6:.2f} +- {row['z_std']*1e6:.2f} um" if r.returncode == 0
                                         else f"exit {r.returncode}: {row['error']}"), flush=True)
    return row


def summarize_runs(rows, names, seeds, scene, threads):
    """Per variant: run time, per-seed errors and the bias (systematic error) against the reference.

    The noise floor is the seed-to-seed std of the references. A chaotic run changed at all is a
    new realization, so its per-seed error |variant - reference| is about 2/sqrt(pi) = 1.13 times
    the floor even for an exact method; what a method gets wrong is its bias, the mean over seeds
    of the paired differences, with standard error std(differences)/sqrt(seeds). The criterion:
    |bias| below the floor for all four quantities. The pooled floor (every variant's spread about
    its own seed mean) shows how well the floor itself is known.
    """
    ref = {r["seed"]: r for r in rows if r["variant"] == "reference (0.05)" and r["exit"] == 0}
    keys = [k for k, _, _ in METRICS]
    noise = {k: statistics.stdev([ref[s][k] for s in ref]) if len(ref) > 1 else float("nan") for k in keys}
    pooled = {}
    for k in keys:
        ss, dof = 0.0, 0
        for name in names:
            vals = [r[k] for r in rows if r["variant"] == name and r["exit"] == 0]
            if len(vals) > 1:
                m = statistics.mean(vals)
                ss += sum((x - m) ** 2 for x in vals)
                dof += len(vals) - 1
        pooled[k] = (ss / dof) ** 0.5 if dof else float("nan")
    summary = {"scene": scene, "seeds": seeds, "threads": threads, "noise_floor": noise,
               "noise_floor_pooled": pooled, "variants": []}
    for name in names:
        mine = [r for r in rows if r["variant"] == name and r["exit"] == 0 and r["seed"] in ref]
        failed = sum(1 for r in rows if r["variant"] == name and r["exit"] != 0)
        if not mine:
            summary["variants"].append({"variant": name, "completed": 0, "failed": failed})
            continue
        v = {"variant": name, "completed": len(mine), "failed": failed,
             "wall_time": statistics.mean(r["wall_time"] for r in mine),
             "lost": sum(int(float(r.get("lost", 0))) for r in mine)}
        for k in keys:
            d = [r[k] - ref[r["seed"]][k] for r in mine]
            v[f"error_{k}"] = statistics.mean(abs(x) for x in d)
            v[f"error_{k}_over_noise"] = v[f"error_{k}"] / noise[k] if noise[k] > 0 else float("nan")
            v[f"bias_{k}"] = statistics.mean(d)
            v[f"bias_{k}_se"] = statistics.stdev(d) / len(d) ** 0.5 if len(d) > 1 else float("nan")
            v[f"bias_{k}_over_floor"] = abs(v[f"bias_{k}"]) / noise[k] if noise[k] > 0 else float("nan")
        v["worst_error_over_noise"] = max(v[f"error_{k}_over_noise"] for k in keys)
        worst = max(keys, key=lambda k: v[f"bias_{k}_over_floor"])
        v["worst_bias_quantity"] = worst
        v["worst_bias_over_floor"] = v[f"bias_{worst}_over_floor"]
        v["worst_bias_over_floor_2se"] = 2 * v[f"bias_{worst}_se"] / noise[worst] if noise[worst] > 0 else float("nan")
        v["bias_below_floor"] = all(v[f"bias_{k}_over_floor"] < 1 for k in keys)
        summary["variants"].append(v)
    return summary


def main():
    global OUTDIR
    ap = argparse.ArgumentParser()
    ap.add_argument("recoat")
    ap.add_argument("spec")
    ap.add_argument("outdir")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--summarize-only", action="store_true", help="recompute the summary from OUTDIR/error-runs.csv")
    a = ap.parse_args()
    OUTDIR = a.outdir
    os.makedirs(OUTDIR, exist_ok=True)
    spec = json.load(open(a.spec))
    seeds = [int(s) for s in a.seeds.split(",")]
    names = [n for n in VARIANTS if n in a.variants.split(",")]
    if "reference (0.05)" not in names:
        names.insert(0, "reference (0.05)")
    rows = []
    if a.summarize_only:
        for r in csv.DictReader(open(os.path.join(OUTDIR, "error-runs.csv"))):
            row = {k: v for k, v in r.items() if v != ""}
            row["seed"], row["exit"] = int(row["seed"]), int(row["exit"])
            for k in ["wall_time", "time_step"] + [m for m, _, _ in METRICS]:
                if k in row:
                    row[k] = float(row[k])
            rows.append(row)
        seeds = sorted({r["seed"] for r in rows})
        names = [n for n in VARIANTS if any(r["variant"] == n for r in rows)]
    for seed in ([] if a.summarize_only else seeds):
        for name in names:
            run(a.recoat, spec, name, seed, a.threads, rows)
    with open(os.path.join(OUTDIR, "error-runs.csv"), "w", newline="") as f:
        keys = ["variant", "seed", "exit", "wall_time", "steps", "time_step", "lost"] + [k for k, _, _ in METRICS] + ["error"]
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    summary = summarize_runs(rows, names, seeds, spec.get("name", a.spec), a.threads)
    json.dump(summary, open(os.path.join(OUTDIR, "error-summary.json"), "w"), indent=2)
    print(summarize.error_table(summary))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4.5))
        shown = [v for v in summary["variants"] if v.get("completed") and v["variant"] != "reference (0.05)"]
        for k, v in enumerate(sorted(shown, key=lambda v: v["wall_time"])):
            y, e = v["worst_bias_over_floor"], v["worst_bias_over_floor_2se"]
            ax.errorbar(v["wall_time"], y, yerr=[[min(e, y)], [e]], fmt="o", ms=6, capsize=3)  # |bias| >= 0
            ax.annotate(v["variant"], (v["wall_time"], y), fontsize=8, xytext=[(5, -12), (5, 10), (5, 22)][k % 3],
                        textcoords="offset points")
        ax.axhline(1.0, color="grey", ls="--", lw=1)
        ax.text(ax.get_xlim()[0], 1.02, "seed-to-seed noise floor", fontsize=8, color="grey")
        ax.set_xlabel("run time [s] (mean over seeds)")
        ax.set_ylabel("worst |bias| / noise floor (Phi_t, z_int mean, std)\nbars: 2 standard errors")
        ax.set_title(f"Error against run time: {summary['scene']} scene, seeds {','.join(map(str, summary['seeds']))}")
        fig.tight_layout()
        fig.savefig(os.path.join(OUTDIR, "error-pareto.png"), dpi=110)
    except ImportError:
        pass


if __name__ == "__main__":
    main()
