#!/usr/bin/env python3
"""Is a larger time-step factor free at the paper's scale? (issue 16, lever 1)

    python3 bench/paper_timestep.py RECOAT [RESULTS_DIR] [--cells 12.5e-6,50e-6] [-o summary.md]

RESULTS_DIR (default bench/results/paper-timestep) holds run folders named gG-sS-fF (studies/run_local.py:
gamma = G gamma_0, powder seed S, time-step factor F; sleeping off, as the kept runs ran before it became the
recoating default: add numerics.sleep.enabled=false to a new one). Every run's final particles are re-measured with
`recoat analyze` at each profile cell (the default and the calibrated one, issue 19), so the verdict
holds for either metric definition.

Per gamma and factor F against the finest factor present (the reference): the bias is the mean over
seeds of the paired difference m(F, seed) - m(ref, seed), +- its standard error; the floor is the
seed-to-seed std of the reference runs, and the pooled floor every factor's spread about its own seed
mean (more degrees of freedom, so the better-known one). A factor passes where |bias| is below the
floor for every metric at every gamma: the same criterion as bench/error_study.py on the quick scene.
"""
import argparse
import collections
import gzip
import json
import os
import re
import shutil
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "studies", "meier2019"))
from calibrate_profile import measure  # noqa: E402  (one definition of the re-measurement)

NAME = re.compile(r"^g([0-9.]+)-s([0-9]+)-f([0-9.]+)$")
METRICS = [("phi_t_mean", "<Phi_t>", "{:+.4f}"), ("phi_t_std", "std Phi_t", "{:+.4f}"),
           ("t_over_t0", "t/t0", "{:+.3f}"), ("std_z_int_over_dmax0", "std z_int/d_max0", "{:+.3f}")]


def measure_run(recoat, folder, cells, work):
    """A studies/run_local.py run folder: its spec, metrics and run record, and its final particles
    re-measured at each profile cell (rays 2.5 um)."""
    spec = json.load(open(os.path.join(folder, "spec.json")))
    metrics = json.load(open(os.path.join(folder, "metrics.json")))
    run = json.load(open(os.path.join(folder, "run.json")))
    csv_path = os.path.join(work, "particles.csv")
    with gzip.open(os.path.join(folder, "particles.csv.gz"), "rb") as src, open(csv_path, "wb") as dst:
        shutil.copyfileobj(src, dst)
    return spec, metrics, run, {cell: measure(recoat, csv_path, spec, 2.5e-6, cell, work) for cell in cells}


def load_runs(root, recoat, cells):
    runs = []
    work = tempfile.mkdtemp(prefix="recoat-paper-timestep-")
    try:
        for name in sorted(os.listdir(root)):
            m = NAME.match(name)
            folder = os.path.join(root, name)
            if not m or not os.path.exists(os.path.join(folder, "metrics.json")):
                continue
            spec, metrics, run, by_cell = measure_run(recoat, folder, cells, work)
            row = {"name": name, "gamma": float(m.group(1)), "seed": int(m.group(2)), "factor": float(m.group(3)),
                   "steps": metrics["run"]["steps"], "wall_time": run["wall_time"] - run.get("paused_seconds", 0.0),
                   "lost": metrics["particles"]["lost"], "peak_overlap": metrics["run"]["peak_relative_overlap"],
                   "by_cell": by_cell}
            runs.append(row)
            print(f"{name}: measured", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return runs


def sd(xs):
    return statistics.stdev(xs) if len(xs) > 1 else float("nan")


def summarize(runs, cells):
    out = []
    by = collections.defaultdict(dict)  # (gamma, factor) -> seed -> run
    for r in runs:
        by[(r["gamma"], r["factor"])][r["seed"]] = r
    gammas = sorted({g for g, _ in by})
    factors = sorted({f for _, f in by})
    ref_factor = factors[0]
    verdict = {f: True for f in factors[1:]}
    unpaired = {f: [] for f in factors[1:]}  # gammas with fewer than 2 paired seeds: no verdict there
    worst = {f: (0.0, "") for f in factors[1:]}
    out.append("Cost: mean steps and wall time per run (1 thread; pauses for other measurements taken out).\n")
    out.append("| gamma / gamma_0 | factor | seeds | steps | wall time [s] | peak overlap / r | lost |")
    out.append("|---|---|---|---|---|---|---|")
    for g in gammas:
        for f in factors:
            rs = list(by.get((g, f), {}).values())
            if rs:
                out.append(f"| {g:g} | {f:g} | {','.join(str(r['seed']) for r in sorted(rs, key=lambda r: r['seed']))} | "
                           f"{statistics.mean(r['steps'] for r in rs):,.0f} | {statistics.mean(r['wall_time'] for r in rs):.0f} | "
                           f"{max(r['peak_overlap'] for r in rs):.3f} | {sum(r['lost'] for r in rs)} |")
    for cell in cells:
        out.append(f"\n### Profile cell {cell * 1e6:g} um (rays 2.5 um)\n")
        out.append("Per gamma: the reference runs' seed mean and floor, then each factor's bias (paired over the seeds "
                   f"both factors ran) +- standard error and |bias| / floor; reference factor {ref_factor:g}.\n")
        out.append("| gamma / gamma_0 | quantity | ref mean | floor (ref seeds) | pooled floor | "
                   + " | ".join(f"bias {f:g} | /floor" for f in factors[1:]) + " |")
        out.append("|---|---|---|---|---|" + "---|---|" * len(factors[1:]))
        for g in gammas:
            ref = by.get((g, ref_factor), {})
            for key, label, fmt in METRICS:
                vals = [r["by_cell"][cell][key] for r in ref.values()]
                floor = sd(vals)
                ss, dof = 0.0, 0
                for f in factors:
                    xs = [r["by_cell"][cell][key] for r in by.get((g, f), {}).values()]
                    if len(xs) > 1:
                        mu = statistics.mean(xs)
                        ss += sum((x - mu) ** 2 for x in xs)
                        dof += len(xs) - 1
                pooled = (ss / dof) ** 0.5 if dof else float("nan")
                cols = []
                for f in factors[1:]:
                    mine = by.get((g, f), {})
                    d = [mine[s]["by_cell"][cell][key] - ref[s]["by_cell"][cell][key] for s in mine if s in ref]
                    if not d:
                        cols.append("- | -")
                        if g not in unpaired[f]:
                            unpaired[f].append(g)
                        continue
                    bias = statistics.mean(d)
                    se = sd(d) / len(d) ** 0.5
                    # The better-known floor judges: the pooled one where there is one.
                    judge = pooled if pooled == pooled else floor
                    ratio = abs(bias) / judge if judge > 0 else float("nan")
                    if len(d) < 2:
                        if g not in unpaired[f]:
                            unpaired[f].append(g)
                    elif not ratio < 1:
                        verdict[f] = False
                    if len(d) >= 2 and ratio > worst[f][0]:
                        worst[f] = (ratio, f"{label} at {g:g} gamma_0, {cell * 1e6:g} um cells")
                    se_text = fmt.format(se).lstrip("+") if se == se else "n/a"
                    cols.append(f"{fmt.format(bias)} +- {se_text} ({len(d)}) | {ratio:.2f}")
                out.append(f"| {g:g} | {label} | {statistics.mean(vals) if vals else float('nan'):.4f} | {floor:.4f} | "
                           f"{pooled:.4f} | " + " | ".join(cols) + " |")
    out.append("")
    for f in factors[1:]:
        out.append(f"- factor {f:g}: {'|bias| below the pooled floor wherever 2 or more seeds pair' if verdict[f] else 'fails'}; "
                   f"worst {worst[f][0]:.2f} of the floor ({worst[f][1]})"
                   + (f"; not judged at gamma / gamma_0 = {', '.join(f'{g:g}' for g in unpaired[f])} (fewer than 2 paired seeds)."
                      if unpaired[f] else "."))
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recoat")
    ap.add_argument("results", nargs="?", default=os.path.join(HERE, "results", "paper-timestep"))
    ap.add_argument("--cells", default="12.5e-6,50e-6")
    ap.add_argument("-o", "--out")
    a = ap.parse_args()
    cells = [float(c) for c in a.cells.split(",")]
    text = summarize(load_runs(a.results, a.recoat, cells), cells)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
