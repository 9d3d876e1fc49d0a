#!/usr/bin/env python3
"""The contacts' relative penetration in each kept run's final particles, against the paper's choice
of k_N ("the expected maximal relative penetrations c_g between contacting particles lie below
2.5 %"; docs/model.md section 3: k_N = 4 pi gamma / 0.025 puts a particle held by its pull-off force
at delta = 0.025 R_eff). Reads results/runs/*/particles.csv.gz (x, y, z, r; y periodic over the bed
width), no simulation. Needs SciPy (apt-get install -y python3-scipy) for the pair search.

    python3 studies/meier2019/penetration.py [--sweep reference] [--runs DIR]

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

HERE = os.path.dirname(os.path.abspath(__file__))


def penetrations(particles_gz, width):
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
    i, j, delta = i[touching], j[touching], delta[touching]
    return delta / (r[i] * r[j] / (r[i] + r[j]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", default="reference", help="the sweep whose runs to read (default: reference)")
    ap.add_argument("--runs", default=os.path.join(HERE, "results", "runs"))
    a = ap.parse_args()
    rows = []
    for sha in sorted(os.listdir(a.runs)):
        folder = os.path.join(a.runs, sha)
        spec = json.load(open(os.path.join(folder, "spec.json")))
        gz = os.path.join(folder, "particles.csv.gz")
        if spec.get("name") != f"meier2019-{a.sweep}" or spec.get("kind", "recoating") != "recoating" or not os.path.exists(gz):
            continue
        rel = penetrations(gz, spec.get("bed", {}).get("width", 1e-3))
        g = spec.get("contact", {}).get("surface_energy", 1e-4)
        rows.append((g, spec.get("powder", {}).get("particles", 21000), spec.get("powder", {}).get("seed", 1), rel))
    print("| gamma / gamma_0 | particles | seed | contacts | delta / R_eff: median | 95 % | 99 % | 99.9 % | max |")
    print("|---|---|---|---|---|---|---|---|---|")
    for g, n, seed, rel in sorted(rows, key=lambda t: t[:3]):
        q = np.percentile(rel, [50, 95, 99, 99.9])
        print(f"| {g / 1e-4:g} | {n:,} | {seed} | {len(rel):,} | " + " | ".join(f"{v:.4f}" for v in q) + f" | {rel.max():.3f} |")


if __name__ == "__main__":
    main()
