#!/usr/bin/env python3
"""Re-measures kept runs at several surface-profile resolutions (issue 19, part 1): the paper
states neither its ray spacing Delta_SR nor its profile cell Delta_SR,int, so this shows how
t / t0, std z_int and <Phi_t> depend on them, run by run, without simulating again.

    python3 studies/meier2019/calibrate_profile.py RECOAT RUNS_DIR [RUNS_DIR ...] -o OUT.csv
        [--cells 2.5e-6,5e-6,10e-6,12.5e-6,20e-6,50e-6] [--rays 2.5e-6] [--bins 1e-4] [--names g0-,g4-] [--sweep reference] [--summary]

Each run folder holds spec.json and particles.csv.gz (studies/run_local.py keeps them). The
window, floor (-t0) and period are the run's own, as the engine measured it (metrics.window, or
0.2-0.8 of the bed; the bed's width, periodic). --bins sets the packing-fraction bins Delta_PF (the
paper's 100 um by default): std Phi_t depends on them. Prints a table; -o writes every number as CSV;
--summary prints instead, per surface energy and cell, the mean +- std over the runs against the
paper's statements (and per bin size, where there are several), and a misfit: the root-mean-square relative miss of every statement a cell
misses (an inequality that holds counts zero), with and without the 4 gamma_0 layer height.
--sweep takes, from this study's results/runs, only the runs of those sweeps as the study stands
(study.current_runs, the rule report.py applies).
"""
import statistics
import argparse
import csv
import gzip
import json
import os
import shutil
import subprocess
import sys
import tempfile

D_MAX0 = 50e-6  # d_max,0 of the paper's reference powder [m]: the unit of its std z_int statements


def analyze(recoat, particles_csv, spec, ray, cell, work, bin_size=1e-4):
    """`recoat analyze` of a run's kept particles at the given resolutions: its metrics document."""
    bed = spec.get("bed", {})
    length, width, t0 = bed.get("length", 5e-3), bed.get("width", 1e-3), bed.get("nominal_thickness", 150e-6)
    win = spec.get("metrics", {}).get("window", {})
    x0, x1 = win.get("x0", 0.0), win.get("x1", 0.0)
    if not x1 > x0:
        x0, x1 = 0.2 * length, 0.8 * length
    out = os.path.join(work, "m")
    r = subprocess.run([recoat, "analyze", particles_csv, "--nominal-thickness", repr(t0), "--floor", repr(-t0),
                        "--window", f"{x0!r}:{x1!r},0:{width!r}", "--periodic-y", repr(width), "--ray-spacing", repr(ray),
                        "--profile-cell", repr(cell), "--bin-size", repr(bin_size), "-o", out], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    return json.load(open(os.path.join(out, "metrics.json")))


def measure(recoat, particles_csv, spec, ray, cell, work, bin_size=1e-4):
    m = analyze(recoat, particles_csv, spec, ray, cell, work, bin_size)
    return {"t_over_t0": m["layer_height"]["mean_over_nominal"], "std_z_int_over_dmax0": m["layer_height"]["std"] / D_MAX0,
            "phi_t_mean": m["packing_fraction"]["mean"], "phi_t_std": m["packing_fraction"]["std"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recoat")
    ap.add_argument("runs", nargs="+", help="folders of run folders")
    ap.add_argument("-o", "--out")
    ap.add_argument("--cells", default="2.5e-6,5e-6,10e-6,12.5e-6,20e-6,50e-6")
    ap.add_argument("--summary", action="store_true")
    ap.add_argument("--rays", default="2.5e-6")
    ap.add_argument("--bins", default="1e-4", help="packing-fraction bin sizes Delta_PF [m]")
    ap.add_argument("--names", default="", help="only runs whose names start with one of these prefixes")
    ap.add_argument("--sweep", default="", help="only the runs of these study sweeps (comma-separated) as the study stands")
    a = ap.parse_args()
    sweeps = [w for w in a.sweep.split(",") if w]
    if sweeps:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from study import current_runs
        current = current_runs()
    cells = [float(x) for x in a.cells.split(",")]
    rays = [float(x) for x in a.rays.split(",")]
    bins = [float(x) for x in a.bins.split(",")]
    prefixes = [p for p in a.names.split(",") if p]
    rows = []
    work = tempfile.mkdtemp(prefix="recoat-calibrate-")
    try:
        for root in a.runs:
            for name in sorted(os.listdir(root)):
                folder = os.path.join(root, name)
                if not os.path.exists(os.path.join(folder, "metrics.json")):
                    continue  # not finished
                if prefixes and not any(name.startswith(p) for p in prefixes):
                    continue
                if sweeps and current.get(name) not in sweeps:
                    continue
                spec = json.load(open(os.path.join(folder, "spec.json")))
                csv_path = os.path.join(work, "particles.csv")
                with gzip.open(os.path.join(folder, "particles.csv.gz"), "rb") as src, open(csv_path, "wb") as dst:
                    shutil.copyfileobj(src, dst)
                for ray in rays:
                    for cell in cells:
                        for bin_size in bins:
                            if cell < ray:
                                continue
                            m = measure(a.recoat, csv_path, spec, ray, cell, work, bin_size)
                            rows.append(dict(run=name, surface_energy=spec.get("contact", {}).get("surface_energy", 0.0),
                                             ray_spacing=ray, profile_cell=cell, bin_size=bin_size, **m))
                print(f"{name}: measured", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if a.out:
        with open(a.out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    if a.summary:
        print(summary(rows))
        return
    print("| run | ray [um] | cell [um] | bin [um] | t/t0 | std z_int / d_max0 | <Phi_t> | std Phi_t |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['run']} | {1e6 * r['ray_spacing']:g} | {1e6 * r['profile_cell']:g} | {1e6 * r['bin_size']:g} | {r['t_over_t0']:.3f} | "
              f"{r['std_z_int_over_dmax0']:.3f} | {r['phi_t_mean']:.3f} | {r['phi_t_std']:.3f} |")


# The paper's statements at t0 = 3 d_max,0 (section 3): (gamma / gamma_0, quantity, kind, value).
STATEMENTS = [(0, "t_over_t0", "about", 0.90), (0, "std_z_int_over_dmax0", "about", 0.20), (0, "phi_t_mean", "about", 0.59),
              (4, "t_over_t0", "about", 0.70), (4, "std_z_int_over_dmax0", "above", 0.60), (4, "phi_t_mean", "below", 0.40),
              (4, "phi_t_std", "about", 0.075)]


def summary(rows):
    groups = {}
    for r in rows:
        groups.setdefault((r["surface_energy"] / 1e-4, r["ray_spacing"], r["profile_cell"], r.get("bin_size", 1e-4)), []).append(r)
    keys = ["t_over_t0", "std_z_int_over_dmax0", "phi_t_mean", "phi_t_std"]

    def ms(rs, k):
        v = [r[k] for r in rs]
        return statistics.mean(v), (statistics.stdev(v) if len(v) > 1 else float("nan"))

    several = len({b for *_, b in groups}) > 1
    out = ["| gamma / gamma_0 | ray [um] | cell [um] | " + ("bin [um] | " if several else "") + "runs | t/t0 | std z_int / d_max,0 | <Phi_t> | std Phi_t |",
           "|---|---|---|---|---|---|---|---|" + ("---|" if several else "")]
    for (g, ray, cell, bin_size), rs in sorted(groups.items()):
        cols = []
        for k in keys:
            m, s = ms(rs, k)
            cols.append(f"{m:.3f} +- {s:.3f}" if s == s else f"{m:.3f}")
        out.append(f"| {g:g} | {ray * 1e6:g} | {cell * 1e6:g} | " + (f"{bin_size * 1e6:g} | " if several else "") + f"{len(rs)} | "
                   + " | ".join(cols) + " |")
    # The last column leaves out the one statement no cell moves much (std Phi_t at 4 gamma_0: the
    # cell changes it only through the bins' height t).
    out += ["", "| cell [um] | " + ("bin [um] | " if several else "") + "misfit, every statement | misfit without the 4 gamma_0 height | "
            "misfit without the 4 gamma_0 std Phi_t |", "|---|---|---|---|" + ("---|" if several else "")]
    for cell, bin_size in sorted({(c, b) for _, _, c, b in groups}):
        misses = []
        for g, k, kind, value in STATEMENTS:
            rs = [r for (gg, _, c, b), v in groups.items() if c == cell and b == bin_size and abs(gg - g) < 1e-9 for r in v]
            if not rs:
                continue
            m = statistics.mean(r[k] for r in rs)
            ok = (kind == "above" and m > value) or (kind == "below" and m < value)
            misses.append(((g, k), 0.0 if ok else (m - value) / value))
        rms = lambda xs: (sum(x * x for x in xs) / len(xs)) ** 0.5 if xs else float("nan")  # noqa: E731
        out.append(f"| {cell * 1e6:g} | " + (f"{bin_size * 1e6:g} | " if several else "") + f"{rms([x for _, x in misses]):.3f} | "
                   f"{rms([x for key, x in misses if key != (4, 't_over_t0')]):.3f} | "
                   f"{rms([x for key, x in misses if key != (4, 'phi_t_std')]):.3f} |")
    return "\n".join(out)


if __name__ == "__main__":
    main()
