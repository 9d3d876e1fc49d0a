#!/usr/bin/env python3
"""Re-measures kept runs at several surface-profile resolutions (issue 19, part 1): the paper
states neither its ray spacing Delta_SR nor its profile cell Delta_SR,int, so this shows how
t / t0, std z_int and <Phi_t> depend on them, run by run, without simulating again.

    python3 studies/meier2019/calibrate_profile.py RECOAT RUNS_DIR [RUNS_DIR ...] -o OUT.csv
        [--cells 2.5e-6,5e-6,10e-6,20e-6,50e-6] [--rays 2.5e-6] [--names g0-,g4-]

Each run folder holds spec.json and particles.csv.gz (studies/run_local.py keeps them). The
window, floor (-t0) and period are the run's own, as the engine measured it (metrics.window, or
0.2-0.8 of the bed; the bed's width, periodic). Prints a table; -o writes every number as CSV.
"""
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


def measure(recoat, particles_csv, spec, ray, cell, work):
    bed = spec.get("bed", {})
    length, width, t0 = bed.get("length", 5e-3), bed.get("width", 1e-3), bed.get("nominal_thickness", 150e-6)
    win = spec.get("metrics", {}).get("window", {})
    x0, x1 = win.get("x0", 0.0), win.get("x1", 0.0)
    if not x1 > x0:
        x0, x1 = 0.2 * length, 0.8 * length
    out = os.path.join(work, "m")
    r = subprocess.run([recoat, "analyze", particles_csv, "--nominal-thickness", repr(t0), "--floor", repr(-t0),
                        "--window", f"{x0!r}:{x1!r},0:{width!r}", "--periodic-y", repr(width), "--ray-spacing", repr(ray),
                        "--profile-cell", repr(cell), "-o", out], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    m = json.load(open(os.path.join(out, "metrics.json")))
    return {"t_over_t0": m["layer_height"]["mean_over_nominal"], "std_z_int_over_dmax0": m["layer_height"]["std"] / D_MAX0,
            "phi_t_mean": m["packing_fraction"]["mean"], "phi_t_std": m["packing_fraction"]["std"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recoat")
    ap.add_argument("runs", nargs="+", help="folders of run folders")
    ap.add_argument("-o", "--out")
    ap.add_argument("--cells", default="2.5e-6,5e-6,10e-6,20e-6,50e-6")
    ap.add_argument("--rays", default="2.5e-6")
    ap.add_argument("--names", default="", help="only runs whose names start with one of these prefixes")
    a = ap.parse_args()
    cells = [float(x) for x in a.cells.split(",")]
    rays = [float(x) for x in a.rays.split(",")]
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
                spec = json.load(open(os.path.join(folder, "spec.json")))
                csv_path = os.path.join(work, "particles.csv")
                with gzip.open(os.path.join(folder, "particles.csv.gz"), "rb") as src, open(csv_path, "wb") as dst:
                    shutil.copyfileobj(src, dst)
                for ray in rays:
                    for cell in cells:
                        if cell < ray:
                            continue
                        m = measure(a.recoat, csv_path, spec, ray, cell, work)
                        rows.append(dict(run=name, surface_energy=spec.get("contact", {}).get("surface_energy", 0.0),
                                         ray_spacing=ray, profile_cell=cell, **m))
                print(f"{name}: measured", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if a.out:
        with open(a.out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    print("| run | ray [um] | cell [um] | t/t0 | std z_int / d_max0 | <Phi_t> | std Phi_t |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['run']} | {1e6 * r['ray_spacing']:g} | {1e6 * r['profile_cell']:g} | {r['t_over_t0']:.3f} | "
              f"{r['std_z_int_over_dmax0']:.3f} | {r['phi_t_mean']:.3f} | {r['phi_t_std']:.3f} |")


if __name__ == "__main__":
    main()
