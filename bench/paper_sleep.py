#!/usr/bin/env python3
"""Does sleeping pay at the paper's scale, and is it free? (issue 16, lever 5)

    python3 bench/paper_sleep.py RECOAT [RESULTS_DIR] [--cell 12.5e-6] [-o summary-sleep.md]

RESULTS_DIR (default bench/results/paper-timestep) holds pairs of run folders gG-sS-fF-sleep and
gG-sS-fF-nosleep (studies/run_local.py; the second with numerics.sleep.enabled false), each pair
run side by side on the 2-core VM from one binary, one core each, so both saw the same host: their
wall and force times compare. Every run's final particles are re-measured with `recoat analyze`
at the default profile cell; the bias of sleeping is the mean over seeds of the paired difference
(sleep - no sleep) +- its standard error, against the seed-to-seed floor of the no-sleep runs.
"""
import argparse
import collections
import os
import re
import shutil
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from paper_timestep import measure_run  # noqa: E402  (one reader of a run folder)

NAME = re.compile(r"^g([0-9.]+)-s([0-9]+)-f([0-9.]+)-(sleep|nosleep)$")
METRICS = [("phi_t_mean", "<Phi_t>", "{:+.4f}"), ("phi_t_std", "std Phi_t", "{:+.4f}"),
           ("t_over_t0", "t/t0", "{:+.3f}"), ("std_z_int_over_dmax0", "std z_int/d_max0", "{:+.3f}")]


def sd(xs):
    return statistics.stdev(xs) if len(xs) > 1 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recoat")
    ap.add_argument("results", nargs="?", default=os.path.join(HERE, "results", "paper-timestep"))
    ap.add_argument("--cell", type=float, default=12.5e-6)
    ap.add_argument("-o", "--out")
    a = ap.parse_args()
    runs = collections.defaultdict(dict)  # (gamma, factor, seed) -> mode -> row
    work = tempfile.mkdtemp(prefix="recoat-paper-sleep-")
    try:
        for name in sorted(os.listdir(a.results)):
            m = NAME.match(name)
            folder = os.path.join(a.results, name)
            if not m or not os.path.exists(os.path.join(folder, "metrics.json")):
                continue
            spec, metrics, run, by_cell = measure_run(a.recoat, folder, [a.cell], work)
            stages = metrics["run"].get("stages", [])
            row = {"steps": metrics["run"]["steps"], "wall": run["wall_time"] - (run.get("paused_seconds") or 0.0),
                   "forces": sum(s["forces"] for s in stages), "commit": run.get("commit", "")[:8],
                   "m": by_cell[a.cell]}
            runs[(float(m.group(1)), float(m.group(3)), int(m.group(2)))][m.group(4)] = row
    finally:
        shutil.rmtree(work, ignore_errors=True)
    out = [f"Sleep on against off, paired per seed (1 thread each, side by side; profile cell {a.cell * 1e6:g} um).\n",
           "| gamma / gamma_0 | factor | seed | steps | wall on / off [s] | forces on / off [s] | on / off (wall) |"
           + "".join(f" {label} on / off |" for _, label, _ in METRICS),
           "|---|---|---|---|---|---|---|" + "---|" * len(METRICS)]
    groups = collections.defaultdict(list)
    for (g, f, s), pair in sorted(runs.items()):
        if set(pair) != {"sleep", "nosleep"}:
            continue
        on, off = pair["sleep"], pair["nosleep"]
        groups[(g, f)].append((on, off))
        cells = "".join(f" {on['m'][k]:.4f} / {off['m'][k]:.4f} |" for k, _, _ in METRICS)
        out.append(f"| {g:g} | {f:g} | {s} | {on['steps']:,} | {on['wall']:.0f} / {off['wall']:.0f} | "
                   f"{on['forces']:.0f} / {off['forces']:.0f} | {on['wall'] / off['wall']:.3f} |{cells}")
    out += ["", "| gamma / gamma_0 | factor | pairs | wall on / off (mean) | quantity | floor (no-sleep seeds) | bias of sleep | /floor |",
            "|---|---|---|---|---|---|---|---|"]
    for (g, f), pairs in sorted(groups.items()):
        ratio = statistics.mean(on["wall"] / off["wall"] for on, off in pairs)
        for k, label, fmt in METRICS:
            diffs = [on["m"][k] - off["m"][k] for on, off in pairs]
            floor = sd([off["m"][k] for _, off in pairs])
            bias = statistics.mean(diffs)
            se = sd(diffs) / len(diffs) ** 0.5 if len(diffs) > 1 else float("nan")
            out.append(f"| {g:g} | {f:g} | {len(pairs)} | {ratio:.3f} | {label} | {floor:.4f} | {fmt.format(bias)} +- {se:.4f} | "
                       f"{abs(bias) / floor if floor == floor and floor > 0 else float('nan'):.2f} |")
    text = "\n".join(out) + "\n"
    if a.out:
        open(a.out, "w").write(text)
    print(text)


if __name__ == "__main__":
    main()
