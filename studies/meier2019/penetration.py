#!/usr/bin/env python3
"""The contacts' relative penetration in each kept run's final particles, against the paper's choice
of k_N ("the expected maximal relative penetrations c_g between contacting particles lie below
2.5 %"; docs/model.md section 3: k_N = 4 pi gamma / 0.025 puts a particle held by its pull-off force
at delta = 0.025 R_eff). Reads results/runs/*/particles.csv.gz (x, y, z, r; y periodic over the bed
width), no simulation. Needs SciPy (apt-get install -y python3-scipy) for the pair search.

    python3 studies/meier2019/penetration.py [--sweep reference,reference-half-width] [--runs DIR] [--all]

Only the runs that are combinations of their sweep as the study stands (study.current_runs, the
rule report.py applies), unless --all: a run kept from former defaults would otherwise be mixed in.

One line per run: its gamma and seed, the contacts, delta / R_eff at the median, 95th, 99th and
99.9th percentile and the maximum. These are the settled particles at the end (the layer and what
stayed in the reservoir); the peak during the spread (`run.peak_relative_overlap`, delta over the
smaller radius) is a transient squeeze under the blade and is not what the paper's 2.5 % bounds.
"""
import argparse
import gzip
import json
import os

import numpy as np
from scipy.spatial import cKDTree

from study import current_runs

HERE = os.path.dirname(os.path.abspath(__file__))


def penetrations(particles_gz, width, window):
    """delta / R_eff of every contact, and a mask of those whose midpoint lies over the metrics'
    window along x (the layer that is measured)."""
    a = np.loadtxt(gzip.open(particles_gz, "rt"), delimiter=",", skiprows=1, ndmin=2)
    x, r = a[:, 1:4].copy(), a[:, 4]
    x[:, 1] %= width
    images = np.vstack([x, x + [0, width, 0], x - [0, width, 0]])
    owner = np.tile(np.arange(len(r)), 3)
    pairs = cKDTree(images).query_pairs(2 * r.max(), output_type="ndarray")
    i, j = owner[pairs[:, 0]], owner[pairs[:, 1]]
    keep = i < j  # each contact once (an image pair and its mirror give i > j)
    i, j, pairs = i[keep], j[keep], pairs[keep]
    delta = r[i] + r[j] - np.linalg.norm(images[pairs[:, 0]] - images[pairs[:, 1]], axis=1)
    touching = delta > 0
    i, j, pairs, delta = i[touching], j[touching], pairs[touching], delta[touching]
    mid = 0.5 * (images[pairs[:, 0], 0] + images[pairs[:, 1], 0])
    return delta / (r[i] * r[j] / (r[i] + r[j])), (mid >= window[0]) & (mid <= window[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", default="reference", help="the sweeps whose runs to read, comma-separated (default: reference)")
    ap.add_argument("--runs", default=os.path.join(HERE, "results", "runs"))
    ap.add_argument("--all", action="store_true", help="also the runs kept from former defaults")
    a = ap.parse_args()
    sweeps = a.sweep.split(",")
    current = current_runs()
    rows = []
    for sha in sorted(os.listdir(a.runs)):
        folder = os.path.join(a.runs, sha)
        spec = json.load(open(os.path.join(folder, "spec.json")))
        gz = os.path.join(folder, "particles.csv.gz")
        sweep = spec.get("name", "").removeprefix("meier2019-")
        if sweep not in sweeps or spec.get("kind", "recoating") != "recoating" or not os.path.exists(gz):
            continue
        if not a.all and current.get(sha) != sweep:
            continue
        length = spec.get("bed", {}).get("length", 5e-3)
        window = spec.get("metrics", {}).get("window", {})
        rel, inside = penetrations(gz, spec.get("bed", {}).get("width", 1e-3),
                                   (window.get("x0", 0.2 * length), window.get("x1", 0.8 * length)))
        g = spec.get("contact", {}).get("surface_energy", 1e-4)
        rows.append((g, spec.get("powder", {}).get("particles", 21000), spec.get("powder", {}).get("seed", 1), rel, inside))
    print("| gamma / gamma_0 | particles | seed | contacts | delta / R_eff: median | 95 % | 99 % | 99.9 % | max "
          "| in the window: contacts | 99.9 % | max |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for g, n, seed, rel, inside in sorted(rows, key=lambda t: t[:3]):
        q = np.percentile(rel, [50, 95, 99, 99.9])
        w = rel[inside]
        print(f"| {g / 1e-4:g} | {n:,} | {seed} | {len(rel):,} | " + " | ".join(f"{v:.4f}" for v in q) + f" | {rel.max():.3f} | "
              + (f"{len(w):,} | {np.percentile(w, 99.9):.4f} | {w.max():.3f} |" if len(w) else "0 | - | - |"))


if __name__ == "__main__":
    main()
