#!/usr/bin/env python3
"""Rebuilds every table and figure of the study from the committed runs alone (no simulation).

    python3 studies/meier2019/report.py [--results DIR] [--figures DIR]

Reads results/runs/*/ (what study.py saved: spec.json, metrics.json, job.json) and writes
  results/all-runs.csv     one row per run: sweep, the spec fields the study varies, all metrics,
                           wall time and steps;
  results/statements.md    every number the paper states in its section 3, the paper's value, ours
                           (mean +- seed std where there are seeds) and a verdict;
  results/sensitivity.md   the tier-3 runs (rolling resistance, the 4 gamma_0 suspects) against the
                           reference at their gamma and width;
  results/remeasured.json  the layer metrics of runs the engine measured at other resolutions than
                           the study's (the spec defaults: a run saved before the profile cell
                           became 20 um, or before metrics said which they were), re-measured
                           from their kept particles (--recoat, once per run and resolution);
  results/rolling.md       the rolling variants against the paper's end values, and the default the rule picks
  results/width.md         the reference at half width against the paper's width (Tier 2 and the
                           rolling sweeps run at half width, study.py);
  figures/*.png            one figure per paper figure: mean and std of Phi_t and z_int against
                           gamma / gamma_0, one line per variation, error bars over seeds; and
                           bulk-packing.png, the settled packing against the paper's two values;
                           alternative-metrics.png, the paper's figure of that name (t0 = 4 d_max,0);
                           continuity.png, the bare substrate fraction against t0 (where the layer
                           becomes continuous).
A run belongs to the sweep its spec is named after (study.py names each sweep's base spec
meier2019-SWEEP). Verdicts: an "about X" statement holds where the paper's X lies within ours
+- max(2 seed std, 10 % of X); an inequality or a trend is checked as stated.
"""
import argparse
import csv
import gzip
import math
import datetime
import functools
import json
import os
import shutil
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from calibrate_profile import analyze  # noqa: E402  (re-measures a kept run with `recoat analyze`)
from study import ARCHIVED, DEEP_BED, GAMMA0, HALF_WIDTH, NO_ROLLING, REFERENCE, SEEDS_OF, SWEEPS, YARDSTICK, current_runs, flatten, saved_runs  # noqa: E402  (one list of sweeps, one reader of the runs)
from run_local import get_path as get  # noqa: E402  (one reader of a dotted spec path; on the path once study is imported)

D_MAX0 = 50e-6  # [m] the unit of the paper's z_int statements (t0 = 3 d_max,0 = 150 um)
FIELDS = ["kind", "contact.surface_energy", "powder.seed", "contact.friction", "contact.restitution", "contact.stiffness",
          "bed.nominal_thickness", "blade.speed", "blade.surface_energy", "substrate.surface_energy", "substrate.friction",
          "contact.rolling.law", "contact.rolling.viscous_coefficient", "contact.rolling.friction", "powder.particles",
          "process.settle_speed"]




# What a spec's metrics section does not set is the schema's default, which a test holds to the engine's.
SCHEMA = os.path.join(HERE, "..", "..", "schemas", "recoating-spec.schema.json")
RESOLUTION = ("ray_spacing", "profile_cell", "bin_size")
LAYER_KEYS = ("packing_fraction", "packing_fraction_nominal", "layer_height", "sublayers", "empty_bin_fraction",
              "bare_substrate_fraction", "resolution")


@functools.lru_cache(maxsize=1)
def metrics_defaults():
    return json.load(open(SCHEMA))["properties"]["metrics"]["properties"]


def wanted_resolution(spec):
    """The resolutions a run's layer is read at: its spec's metrics fields, else today's defaults."""
    defaults = metrics_defaults()
    given = spec.get("metrics", {}) or {}
    return {k: given.get(k, defaults[k]["default"]) for k in RESOLUTION}


def same_resolution(a, b):
    return a is not None and all(math.isclose(a[k], b[k], rel_tol=1e-9) for k in RESOLUTION)


def remeasure(results, recoat):
    """Every kept recoating run's layer metrics at the study's resolutions (`wanted_resolution`):
    the engine's own where its metrics say they were read there, else re-measured by `recoat
    analyze` from the run's kept particles, at its own window, once, and kept in
    results/remeasured.json, so that the report needs no build once they are in. A default that
    changes (the profile cell became 20 um on 2026-12-25) re-reads every run without simulating."""
    path = os.path.join(results, "remeasured.json")
    kept = json.load(open(path)) if os.path.exists(path) else {}
    added, left = 0, 0
    out = []
    for sha, spec, m, job in saved_runs(os.path.join(results, "runs")):
        if spec.get("kind") != "packing":
            want = wanted_resolution(spec)
            folder = os.path.join(results, "runs", sha)
            if not same_resolution(m.get("resolution"), want):
                if not same_resolution(kept.get(sha, {}).get("resolution"), want):
                    if recoat and os.path.exists(recoat) and os.path.exists(os.path.join(folder, "particles.csv.gz")):
                        kept[sha] = remeasured(recoat, folder, spec, want)
                        added += 1
                if same_resolution(kept.get(sha, {}).get("resolution"), want):
                    m = {**m, **kept[sha]}
                else:
                    left += 1
        out.append((sha, spec, m, job))
    if added:
        with open(path, "w") as f:
            json.dump(kept, f, indent=1, sort_keys=True)
            f.write("\n")
    if left:
        print(f"report: {left} runs measured at other resolutions than the study's and not re-measured "
              f"(no {recoat}): their layer metrics are the engine's", file=sys.stderr)
    return out


def remeasured(recoat, folder, spec, res):
    work = tempfile.mkdtemp(prefix="recoat-report-")
    try:
        particles = os.path.join(work, "particles.csv")
        with gzip.open(os.path.join(folder, "particles.csv.gz"), "rb") as src, open(particles, "wb") as dst:
            shutil.copyfileobj(src, dst)
        m = analyze(recoat, particles, spec, res["ray_spacing"], res["profile_cell"], work, res["bin_size"])
        m["resolution"] = dict(res)  # what was asked (an analyze older than the field would not say)
        return {k: m[k] for k in LAYER_KEYS if k in m}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def load(results, recoat=None):
    runs = []
    nan = float("nan")
    for sha, spec, m, job in remeasure(results, recoat):
        if spec.get("kind") == "packing":  # a settled bed: no layer, one bulk packing fraction
            runs.append({
                "sha": sha, "sweep": spec.get("name", "").removeprefix("meier2019-"), "spec": spec, "metrics": m,
                "gamma": get(spec, "contact.surface_energy", 0.0) / GAMMA0, "seed": get(spec, "powder.seed", 1),
                "t0": nan, "phi": nan, "phi_std": nan, "phi_t0": nan, "t_over_t0": nan, "z": nan, "z_std": nan,
                "empty": nan, "bare": nan, "reservoir": nan, "sublayers": [], "bulk": m["bulk_packing_fraction"],
                "wall_time": job.get("wall_time") or m["run"].get("wall_time"), "steps": m["run"]["steps"], "job": job})
            continue
        t0 = get(spec, "bed.nominal_thickness", 150e-6)
        subl = m.get("sublayers", [])
        runs.append({
            "sha": sha, "folder": os.path.join(results, "runs", sha), "sweep": spec.get("name", "").removeprefix("meier2019-"),
            "spec": spec, "metrics": m, "gamma": get(spec, "contact.surface_energy", 0.0) / GAMMA0, "seed": get(spec, "powder.seed", 1), "t0": t0,
            "phi": m["packing_fraction"]["mean"], "phi_std": m["packing_fraction"]["std"],
            "phi_t0": m["packing_fraction_nominal"]["mean"],
            "t_over_t0": m["layer_height"]["mean_over_nominal"], "z": m["layer_height"]["mean"] / D_MAX0,
            "z_std": m["layer_height"]["std"] / D_MAX0, "empty": m.get("empty_bin_fraction", 0.0),
            "bare": m.get("bare_substrate_fraction", nan),
            "reservoir": m.get("reservoir_packing_fraction", float("nan")),
            "sublayers": [s["packing_fraction"] for s in subl], "bulk": nan,
            "wall_time": job.get("wall_time") or m["run"].get("wall_time"), "steps": m["run"]["steps"], "job": job})
    return runs


def write_csv(runs, path):
    rows = []
    for r in runs:
        row = {"sweep": r["sweep"], "spec_sha256": r["sha"]}
        for f in FIELDS:
            v = get(r["spec"], f)
            row[f] = "" if v is None else json.dumps(v)
        flatten(r["metrics"], "", row)
        rows.append(row)
    cols = ["sweep", "spec_sha256"] + FIELDS
    cols += sorted({k for row in rows for k in row} - set(cols))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)


class Stat:
    """A quantity over a group of runs (the seeds of one case): mean, seed std, count."""

    def __init__(self, values):
        self.values = [v for v in values if v == v]
        self.n = len(self.values)
        self.mean = statistics.mean(self.values) if self.values else float("nan")
        self.sd = statistics.stdev(self.values) if self.n > 1 else float("nan")

    def text(self, fmt="{:.3f}"):
        if not self.n:
            return "not run yet"
        s = fmt.format(self.mean)
        return s + (f" +- {fmt.format(self.sd)} ({self.n} seeds)" if self.n > 1 else " (1 seed)")


def pick(runs, sweep, gamma=None, **fields):
    """The runs of a sweep (with those of the sweeps that add seeds to it, study.SEEDS_OF) at gamma and fields."""
    sweeps = (sweep,) + SEEDS_OF.get(sweep, ())
    out = []
    for r in runs:
        if r["sweep"] not in sweeps or (gamma is not None and abs(r["gamma"] - gamma) > 1e-9):
            continue
        if all(abs(get(r["spec"], k.replace("__", "."), float("nan")) - v) <= 1e-12 * max(1.0, abs(v)) for k, v in fields.items()):
            out.append(r)
    return out


def stat(runs, key, index=None):
    return Stat([r[key][index] if index is not None and len(r[key]) > index else (r[key] if index is None else float("nan"))
                 for r in runs])


def tolerance(s, value):
    """The table's "about" tolerance around value: max(2 seed std of s, 10 % of value)."""
    return max(2 * s.sd if s.sd == s.sd else 0.0, 0.1 * abs(value))


def about(s, paper):
    if not s.n:
        return "-"
    tol = tolerance(s, paper)
    return "holds" if abs(s.mean - paper) <= tol else f"differs by {s.mean - paper:+.3f}"


def check(s, ok):
    return "-" if not s.n else ("holds" if ok(s.mean) else "does not hold")


def reference_for(run):
    """The reference sweep a run is compared with: the one at its bed width (study.py: Tier 2 and the
    rolling sweeps run at half width, against `reference-half-width`), and on its base (the sweeps
    kept from before the rolling default, study.NO_ROLLING, against the reference as it ran then)."""
    half = abs(get(run["spec"], "bed.width", 1e-3) - HALF_WIDTH) < 1e-12
    return ("reference-half-width" if half else "reference") + ("-none" if run["sweep"] in NO_ROLLING else "")


MONOLAYER_BARE = 1 - math.pi / (2 * math.sqrt(3))  # the substrate a dense single layer of equal spheres leaves bare
CONTINUOUS_BARE = 0.01  # our reading of the paper's "only a few blank spots"


def over_thickness(runs, g, key, index=None):
    """A quantity at t0 = 1, 2, 3, 4 d_max,0 at gamma g, all at half width (the layer-thickness
    sweeps and the half-width reference), as [(t0 / d_max,0, Stat over seeds)]."""
    out = []
    for n in (1, 2, 3, 4):
        if n == 3:
            chosen = pick(runs, "reference-half-width", g)
        else:
            sweep = "layer-thickness-4dmax" if n == 4 else "layer-thickness"
            chosen = [r for r in pick(runs, sweep, g) if abs(r["t0"] - n * D_MAX0) < 1e-12]
        out.append((n, stat(chosen, key, index)))
    return out


def continuous_from(runs, g):
    """The bare substrate fraction at t0 = 1, 2, 3, 4 d_max,0 at gamma g (over_thickness)."""
    return over_thickness(runs, g, "bare")


def thickness_rows(runs):
    """The paper's statements on how the layer changes with t0 (its section "layer thickness")."""
    gammas = (0, 0.25, 1, 4)
    rows = []
    series = {key: {g: over_thickness(runs, g, key) for g in gammas} for key in ("phi", "t_over_t0", "z", "z_std")}
    done = lambda key, ns: all(b.n for g in gammas for n, b in series[key][g] if n in ns)  # noqa: E731

    def rising(key, ns):
        return all(all(a.mean < b.mean for (n, a), (m, b) in zip(s, s[1:]) if n in ns and m in ns)
                   for s in series[key].values())

    def shown(key, ns, f=lambda n, v: v):
        return "; ".join(f"{g:g}: " + ", ".join(f"{f(n, b.mean):.3f}" for n, b in series[key][g] if n in ns and b.n)
                         for g in gammas)
    rows.append(("<Phi_t> rises with t0 (d_max,0 to 4 d_max,0), every gamma (listed: t0 = 1, 2, 3, 4 d_max,0)", "rises",
                 shown("phi", (1, 2, 3, 4)), "-" if not done("phi", (1, 2, 3, 4)) else
                 ("holds" if rising("phi", (1, 2, 3, 4)) else "does not hold")))
    rows.append(("t / t0 rises with t0 from 2 to 4 d_max,0, every gamma", "rises", shown("t_over_t0", (2, 3, 4)),
                 "-" if not done("t_over_t0", (2, 3, 4)) else ("holds" if rising("t_over_t0", (2, 3, 4)) else "does not hold")))
    # "Almost independent of t0" read against what does depend on something: the quantity's range over
    # t0 = 2-4 d_max,0 at each gamma must stay below its change from gamma 0 to 4 gamma_0 at 3 d_max,0.
    for key, label, f in (("z", "(t - t0) / d_max,0", lambda n, v: v - n), ("z_std", "std z_int / d_max,0", lambda n, v: v)):
        ok = "-"
        if done(key, (2, 3, 4)):
            at3 = {g: f(3, dict(series[key][g])[3].mean) for g in gammas}
            across = abs(at3[4] - at3[0])
            spans = [max(f(n, b.mean) for n, b in series[key][g] if n > 1) - min(f(n, b.mean) for n, b in series[key][g] if n > 1)
                     for g in gammas]
            ok = "holds" if max(spans) < across else "does not hold"
            label_span = f" (range over t0 at most {max(spans):.3f}, change over gamma {across:.3f})"
        else:
            label_span = ""
        rows.append((f"{label} almost independent of t0 (2-4 d_max,0){label_span}", "almost independent",
                     shown(key, (2, 3, 4), f), ok))
    return rows


def statements(runs):
    ref = lambda g: pick(runs, "reference", g)  # noqa: E731  (Tier 1: the paper's width)
    base = lambda g: pick(runs, "reference-half-width", g)  # noqa: E731  (what a Tier 2 variation changes)
    rows = []

    def add(text, paper, s, verdict, fmt="{:.3f}", calibration=False):
        rows.append((text + (" [c]" if calibration else ""), paper, s.text(fmt), verdict))

    for g, paper, label in ((0, 0.60, "gamma 0"), (4, 0.40, "4 gamma_0")):
        s = stat(ref(g), "phi")
        add(f"<Phi_t>, {label} (t0 = 3 d_max,0, V0)", "almost 60 %" if g == 0 else "below 40 %", s,
            check(s, lambda x: 0.55 <= x <= 0.60) if g == 0 else check(s, lambda x: x < 0.40), calibration=True)
    for g, paper in ((0, 0.90), (4, 0.70)):
        s = stat(ref(g), "t_over_t0")
        add(f"t / t0, {'gamma 0' if g == 0 else '4 gamma_0'}", f"~{paper:.2f}", s, about(s, paper), calibration=True)
    for g, paper in ((0, 0.025), (4, 0.075)):
        s = stat(ref(g), "phi_std")
        add(f"std Phi_t, {'gamma 0' if g == 0 else '4 gamma_0'}", f"{paper:.3f}", s, about(s, paper), "{:.4f}", calibration=True)
    s = stat(ref(0), "z_std")
    add("std z_int / d_max,0, gamma 0", "~0.20", s, about(s, 0.20), calibration=True)
    s = stat(ref(4), "z_std")
    add("std z_int / d_max,0, 4 gamma_0", "above 0.60", s, check(s, lambda x: x > 0.60), calibration=True)
    for g, paper in ((0, 0.62), (4, 0.54)):
        s = stat(ref(g), "reservoir")
        add(f"packing after settling (reservoir), {'gamma 0' if g == 0 else '4 gamma_0'}", f"{paper:.2f}", s, about(s, paper))
    for g, paper in ((0, 0.62), (4, 0.54)):
        s = stat(pick(runs, "bulk-packing", g), "bulk")
        add(f"bulk packing after settling (deep bed, middle half), {'gamma 0' if g == 0 else '4 gamma_0'}", f"{paper:.2f}", s,
            about(s, paper))
    t4 = lambda g: pick(runs, "layer-thickness-4dmax", g)  # noqa: E731
    # The paper's densest sub-layer is read in its t0 = 4 d_max,0 figure ("alternative metrics"):
    # at t0 = 3 d_max,0 the 4 gamma_0 layer is ~1.9 d_max,0 thick on average, so [d, 2d] holds its surface.
    for g, paper in ((0, 0.61), (4, 0.46)):
        s = stat(t4(g), "sublayers", 1)
        add(f"t0 = 4 d_max,0: densest sub-layer [d, 2d], {'gamma 0' if g == 0 else '4 gamma_0'}", f"{paper:.2f}", s, about(s, paper))
    for i, paper in enumerate((0.56, 0.62, 0.62)):
        s = stat(t4(0), "sublayers", i)
        add(f"t0 = 4 d_max,0, gamma 0: sub-layer {i + 1} (from the bottom)", f"~{paper:.2f}", s, about(s, paper))
    s = stat(t4(0), "phi")
    add("t0 = 4 d_max,0, gamma 0: <Phi_t>", "~0.58", s, about(s, 0.58))
    s = stat(t4(4), "z")
    add("t0 = 4 d_max,0, 4 gamma_0: <z_int> / d_max,0", "~3.1", s, about(s, 3.1))
    s = stat(t4(4), "z_std")
    add("t0 = 4 d_max,0, 4 gamma_0: std z_int / d_max,0", "~0.6", s, about(s, 0.6))
    # The paper's reason the third sub-layer is looser than the bottom one at 4 gamma_0: the surface's
    # depressions, <z_int> - std z_int ~ 2.5 d_max,0, reach into [2d, 3d].
    a, b = stat(t4(4), "sublayers", 0), stat(t4(4), "sublayers", 2)
    rows.append(("t0 = 4 d_max,0, 4 gamma_0: sub-layer 3 [2d, 3d] looser than sub-layer 1 [0, d]", "below",
                 f"{b.text()} vs {a.text()}", "-" if not (a.n and b.n) else ("holds" if b.mean < a.mean else "does not hold")))
    s = Stat([r["z"] - r["z_std"] for r in t4(4)])
    add("t0 = 4 d_max,0, 4 gamma_0: (<z_int> - std z_int) / d_max,0", "2.5", s, about(s, 2.5))
    rows.extend(thickness_rows(runs))
    # "Continuous" is read off the substrate seen from above (the bare substrate fraction): a layer
    # shows more of it than a dense single layer of equal spheres does (MONOLAYER_BARE) only where it
    # is not even one layer, and "only a few blank spots" is read as below CONTINUOUS_BARE.
    t1 = [r for r in runs if r["sweep"] == "layer-thickness" and abs(r["t0"] - D_MAX0) < 1e-12]
    bare1 = [(g, stat([r for r in t1 if abs(r["gamma"] - g) < 1e-9], "bare")) for g in (0, 0.25, 1, 4)]
    have = [(g, b.mean) for g, b in bare1 if b.n]
    rows.append((f"t0 = d_max,0: no continuous layer (bare substrate fraction above a dense single layer's {MONOLAYER_BARE:.3f}, all gamma)",
                 "sparse", ", ".join(f"{g:g}: {v:.3f}" for g, v in have) or "not run yet",
                 "-" if len(have) < 4 else ("holds" if all(v > MONOLAYER_BARE for _, v in have) else "does not hold")))
    for g, paper in ((0, 2), (0.25, 2), (1, 3), (4, 4)):
        fracs = continuous_from(runs, g)
        done = all(b.n for _, b in fracs)
        first = next((n for n, b in fracs if b.mean < CONTINUOUS_BARE), "above 4") if done else "-"
        seen = ", ".join(f"{n:g}: {b.mean:.4f}" for n, b in fracs if b.n)
        label = {0: "gamma 0", 0.25: "0.25 gamma_0", 1: "gamma_0", 4: "4 gamma_0"}[g]
        rows.append((f"continuous layer (bare substrate below {CONTINUOUS_BARE:.0%}) from t0 = ? d_max,0, {label}",
                     f"{paper}", f"{first} (bare at t0 / d_max,0 = {seen or 'not run yet'})",
                     "-" if not done else ("holds" if first == paper else "does not hold")))
    for g in (0, 4):
        a, b = stat(base(g), "phi"), stat(t4(g), "phi")
        spread = max(2 * (a.sd if a.sd == a.sd else 0.0), 0.02)
        rows.append((f"t0 = 3 d_max,0 close to 4 d_max,0: <Phi_t>, {'gamma 0' if g == 0 else '4 gamma_0'}", "close",
                     f"{a.text()} vs {b.text()}", "-" if not (a.n and b.n) else
                     ("holds" if abs(a.mean - b.mean) <= spread else f"differs by {b.mean - a.mean:+.3f}")))
    fast = lambda g: pick(runs, "blade-speed-10x", g, contact__friction=0.4)  # noqa: E731
    s = stat(fast(0), "t_over_t0")
    add("10 V0, gamma 0: t / t0", "below 0.5", s, check(s, lambda x: x < 0.5))
    gaps = [(g, stat(base(g), "t_over_t0"), stat(fast(g), "t_over_t0")) for g in (0, 0.25, 1, 4)]
    have = [(g, a.mean - b.mean) for g, a, b in gaps if a.n and b.n]
    rows.append(("t(V0) - t(10 V0) shrinks as gamma grows", "shrinks", ", ".join(f"{g:g}: {d:+.3f}" for g, d in have) or "not run yet",
                 "-" if len(have) < 4 else ("holds" if all(x[1] > y[1] for x, y in zip(have, have[1:])) else "does not hold")))
    phis = [(g, stat(fast(g), "phi")) for g in (0, 0.25, 1, 4)]
    have = [(g, s.mean) for g, s in phis if s.n]
    rows.append(("<Phi_t> falls with gamma at 10 V0", "falls", ", ".join(f"{g:g}: {v:.3f}" for g, v in have) or "not run yet",
                 "-" if len(have) < 4 else ("holds" if all(x[1] > y[1] for x, y in zip(have, have[1:])) else "does not hold")))
    # The section's other statements on the height at 10 V0 (added once the sweep was in): it rises
    # from gamma 0 to gamma_0 (the paper: for V_B >= 5 V0), falls again to 4 gamma_0, and doubling
    # mu raises it "slightly", read as the gamma_B = 0 rows read it (a size within the tolerance).
    t10 = {g: stat(fast(g), "t_over_t0") for g in (0, 1, 4)}
    for label, lo, hi in (("rises from gamma 0 to gamma_0", 0, 1), ("falls again from gamma_0 to 4 gamma_0", 4, 1)):
        a, b = t10[lo], t10[hi]
        rows.append((f"10 V0: t / t0 {label}", "rises" if lo == 0 else "falls", f"{'gamma 0' if lo == 0 else '4 gamma_0'}: {a.text()} vs gamma_0: {b.text()}",
                     "-" if not (a.n and b.n) else ("holds" if b.mean > a.mean else "does not hold")))
    rises = []
    for g in (0, 0.25, 1, 4):
        a, b = stat(fast(g), "t_over_t0"), stat(pick(runs, "blade-speed-10x", g, contact__friction=0.8), "t_over_t0")
        if a.n and b.n:
            rises.append((g, b.mean - a.mean, b.mean - a.mean <= tolerance(a, a.mean)))
    verdict = "-"
    if len(rises) == 4:
        verdict = ("does not hold" if any(d <= 0 for _, d, _ in rises) else "holds" if all(ok for *_, ok in rises) else
                   "direction holds, size does not at " + ", ".join(f"{g:g}" for g, _, ok in rises if not ok))
    rows.append(("10 V0, mu doubled: t / t0 slightly up, every gamma", "slightly up",
                 ", ".join(f"{g:g}: {d:+.3f}" for g, d, _ in rises) or "not run yet", verdict))
    # "Slightly" and "noticeably" are sizes as well as signs, read with the table's "about" tolerance,
    # max(2 seed std, 10 % of the reference value): a slight change stays within it, a noticeable one
    # leaves it; "about unchanged" is no change beyond it. The change is printed in seed std too.
    for key, label, paper, want, size in (("t_over_t0", "t / t0", "slightly up", +1, "slight"),
                                          ("z_std", "std z_int", "slightly down", -1, "slight"),
                                          ("phi_std", "std Phi_t", "noticeably down", -1, "noticeable"),
                                          ("phi", "<Phi_t>", "about unchanged", 0, "none")):
        a, b = stat(base(4), key), stat(pick(runs, "blade-no-adhesion", 4), key)
        ok, shown = "-", ""
        if a.n and b.n:
            change = b.mean - a.mean
            tol = tolerance(a, a.mean)
            shown = f": {change:+.3f}" + (f", {change / a.sd:+.1f} seed std" if a.sd == a.sd and a.sd > 0 else "")
            if want == 0:
                ok = "holds" if abs(change) <= tol else "does not hold"
            elif change * want <= 0:
                ok = "does not hold"
            elif size == "slight":
                ok = "holds" if abs(change) <= tol else f"direction holds, size does not ({abs(change) / abs(a.mean):.0%} of the value)"
            else:
                ok = "holds" if abs(change) > tol else "direction holds, within the seed spread"
        rows.append((f"gamma_B = 0 at 4 gamma_0: {label}", paper, f"{a.text()} -> {b.text()}{shown}", ok))
    # The paper: "in both metrics [the mean layer height and the surface roughness] the level of
    # non-cohesive powders is not reached".
    for key, label, worse in (("t_over_t0", "t / t0", lambda b, a0: b < a0), ("z_std", "std z_int", lambda b, a0: b > a0)):
        a0, b4 = stat(base(0), key), stat(pick(runs, "blade-no-adhesion", 4), key)
        rows.append((f"gamma_B = 0 at 4 gamma_0: the gamma 0 level of {label} not reached", "not reached",
                     f"{b4.text()} vs {a0.text()}", "-" if not (a0.n and b4.n) else ("holds" if worse(b4.mean, a0.mean) else "does not hold")))
    sub = lambda g, gw, mw: pick(runs, f"substrate-{'0' if g == 0 else ('4g0' if g == 4 else ('g0' if g == 1 else '0.25g0'))}",  # noqa: E731
                                 g, substrate__surface_energy=gw * g * GAMMA0, substrate__friction=mw)
    s = stat(sub(4, 0, 0.4), "phi")
    add("gamma_W = 0, mu_W = mu, 4 gamma_0: no layer (<Phi_t>)", "0", s, check(s, lambda x: x < 0.05))
    s = stat(sub(4, 0, 0.4), "t_over_t0")
    add("gamma_W = 0, mu_W = mu, 4 gamma_0: no layer (t / t0)", "0", s, check(s, lambda x: x < 0.1))
    s = stat(sub(4, 0.25, 0.4), "bare")
    add(f"gamma_W = gamma/4, 4 gamma_0: patchy (bare substrate fraction above a dense single layer's {MONOLAYER_BARE:.3f})",
        "patchy", s, check(s, lambda x: x > MONOLAYER_BARE))
    a, b = stat(sub(4, 0, 0.8), "phi"), stat(sub(4, 0.25, 0.4), "phi")
    rows.append(("gamma_W = 0 with 2 mu about as gamma/4 (<Phi_t>, 4 gamma_0)", "about equal", f"{a.text()} vs {b.text()}",
                 "-" if not (a.n and b.n) else ("holds" if abs(a.mean - b.mean) <= 0.1 * max(a.mean, b.mean, 0.05) else "does not hold")))
    a, b = stat(sub(4, 0.5, 0.4), "phi"), stat(pick(runs, "blade-no-adhesion", 4), "phi")
    rows.append(("gamma_W = gamma/2 close to gamma_W = gamma (<Phi_t>, 4 gamma_0, gamma_B = 0)", "close", f"{a.text()} vs {b.text()}",
                 "-" if not (a.n and b.n) else ("holds" if abs(a.mean - b.mean) <= 0.1 * b.mean else "does not hold")))
    a, b = stat(sub(4, 0.5, 0.4), "phi"), stat(sub(4, 0.5, 0.8), "phi")
    rows.append(("mu_W doubled at gamma_W = gamma/2 negligible (<Phi_t>, 4 gamma_0)", "negligible", f"{a.text()} vs {b.text()}",
                 "-" if not (a.n and b.n) else ("holds" if abs(a.mean - b.mean) <= 0.1 * a.mean else "does not hold")))
    # The range over the whole grid, gamma_W = gamma (gamma_B = 0) included; a gamma counts once
    # all seven settings are in, and one still running is shown with how many are.
    spans, partial = [], []
    for g in (0.25, 1, 4):
        vals = [stat(sub(g, gw, mw), "phi") for gw in (0.5, 0.25, 0) for mw in (0.4, 0.8)]
        vals = [v.mean for v in vals + [stat(pick(runs, "blade-no-adhesion", g), "phi")] if v.n]
        if len(vals) == 7:
            spans.append((g, max(vals) - min(vals)))
        elif vals:
            partial.append(f"{g:g}: {len(vals)} of 7 in")
    rows.append(("low gamma much less sensitive to gamma_W (range of <Phi_t> over gamma_W = gamma, gamma/2, gamma/4, 0 "
                 "and mu_W = mu, 2 mu)", "smaller at low gamma",
                 ", ".join([f"{g:g}: {d:.3f}" for g, d in spans] + partial) or "not run yet",
                 "-" if len(spans) < 3 else ("holds" if spans[0][1] < spans[-1][1] and spans[1][1] < spans[-1][1] else "does not hold")))
    for sweep, label in (("friction-1.5x", "mu x 1.5"), ("restitution-1.5x", "c_COR x 1.5"), ("stiffness-4x", "k_N x 4")):
        diffs = []
        for g in (0, 0.25, 1):
            a, b = stat(base(g), "phi"), stat(pick(runs, sweep, g), "phi")
            if a.n and b.n:
                diffs.append((g, b.mean - a.mean, 2 * a.sd if a.sd == a.sd else float("nan")))
        rows.append((f"{label}: <Phi_t> change small, within the seed spread (gamma < 4 gamma_0)", "within spread",
                     ", ".join(f"{g:g}: {d:+.3f} (2 sd {s:.3f})" for g, d, s in diffs) or "not run yet",
                     "-" if len(diffs) < 3 else ("holds" if all(abs(d) <= s for _, d, s in diffs) else "does not hold")))
    return rows


def sensitivity(runs):
    """Tier 3 (rolling resistance, the 4 gamma_0 suspects): each run against the reference at its gamma
    and width, as (text, ours, reference mean +- seed std, shift in reference seed std) per metric."""
    rows = []
    for sweep, tier, changes, vary, *_ in SWEEPS:
        if tier != 3:
            continue
        for r in sorted(pick(runs, sweep), key=lambda r: (r["gamma"], json.dumps([get(r["spec"], f) for f, _ in vary]))):
            if reference_for(r) == sweep:  # an archived reference (reference-none, ...) is its own yardstick
                continue
            varied = ", ".join(f"{f} = {get(r['spec'], f)}" for f, _ in vary if f != "contact.surface_energy")
            cells = []
            for key, fmt in (("phi", "{:.3f}"), ("t_over_t0", "{:.3f}"), ("z_std", "{:.3f}"), ("phi_std", "{:.4f}")):
                yard, fields = YARDSTICK.get(sweep, (reference_for(r), {}))
                ref = stat(pick(runs, yard, r["gamma"], **fields), key)
                shift = (r[key] - ref.mean) / ref.sd if ref.n > 1 and ref.sd > 0 else float("nan")
                cells.append(fmt.format(r[key]) + (f" ({shift:+.1f} sd)" if shift == shift else ""))
            rows.append((sweep, f"{r['gamma']:g}", varied, *cells))
    return rows


# The rule that chooses the rolling default (issue 19, 1b), written on 2026-12-22 before any of the
# rolling runs had finished. The paper's numbers at both ends of its range, gamma 0 and 4 gamma_0
# (t0 = 3 d_max,0, V0): (key, gamma, value, kind) with kind "about", "below" or "above".
ROLLING_TARGETS = [("phi", 0, 0.60, "about"), ("phi", 4, 0.40, "below"), ("t_over_t0", 0, 0.90, "about"),
                   ("t_over_t0", 4, 0.70, "about"), ("phi_std", 0, 0.025, "about"), ("phi_std", 4, 0.075, "about"),
                   ("z_std", 0, 0.20, "about"), ("z_std", 4, 0.60, "above")]
ROLLING_VARIANTS = [("none (reference-half-width-none)", "reference-half-width-none", {}),
                    ("viscous, eta_R = 2e-4 s", "rolling-viscous", {"contact__rolling__viscous_coefficient": 2e-4}),
                    ("viscous, eta_R = 6e-4 s", "rolling-viscous", {"contact__rolling__viscous_coefficient": 6e-4}),
                    ("spring, mu_R = 0.05", "rolling-spring", {"contact__rolling__friction": 0.05}),
                    ("spring, mu_R = 0.1", "rolling-spring", {"contact__rolling__friction": 0.1}),
                    ("spring, mu_R = 0.2", "rolling-spring", {"contact__rolling__friction": 0.2})]
# Variants re-run on the reference's three seeds, each with its 50 um blade twin (study.py): the
# one-seed leader's pair decides, others' are kept as evidence. Spring 0.1 added when its 4 gamma_0
# run took the one-seed lead (2026-12-22), before either set ran.
ROLLING_SEEDED = {"viscous, eta_R = 2e-4 s": ("rolling-viscous-seeds", "rolling-viscous-blade-thin"),
                  "spring, mu_R = 0.1": ("rolling-spring-seeds", "rolling-spring-blade-thin")}
# The rolling law (the one-seed leader) and the blade thickness chosen together: of the four pairs
# (none or the leader; 0.2 mm or 50 um blade), on three seeds, the one with the smallest summed
# distance becomes the default if it beats the current pair and holds at least as many values.
# Added on 2026-12-22, before any of the new pairs' runs.
CURRENT_PAIR = ("none, 0.2 mm blade", "reference-half-width-none")
THIN_PAIR = ("none, 50 um blade", "blade-thin-seeds")


def leader_of(scores):
    """The one-seed variant with the smallest summed distance, once every variant is scored."""
    others = [v for v, *_ in ROLLING_VARIANTS[1:]]
    return min(others, key=lambda v: scores[v][0]) if all(v in scores for v in others) else None


def rolling_choice(runs):
    """results/rolling.md: each rolling variant against the paper's eight end values, and the default
    the rule picks. Distance of one value: |ours - paper| / tol for an "about" (tol the table's, from
    the reference's seed std), 0 for a bound that holds, else |ours - bound| / (10 % of the bound);
    a value holds at distance <= 1 (about) or 0 (bound). The rule: if no variant moves any of the
    four metrics at gamma 0, gamma_0 or 4 gamma_0 beyond the "about" tolerance around the reference,
    rolling resistance is immaterial and the default stays none (it costs time); otherwise the default
    is the variant with the smallest summed distance, if that is below none's and it holds at least
    as many values as none, else none. Amended on 2026-12-22, with 9 of the 15 runs in and before the
    choice, in two ways. The leader's comparison with none is made on three seeds, since none's seeds
    one at a time strayed from 6.6 to 8.7 and the one-seed lead was then 0.1. And the blade's
    thickness is chosen with the law: of the four pairs (none or the one-seed leader; 0.2 mm or
    50 um blade), on three seeds, the smallest summed distance becomes the default if it is below
    the current pair's and holds at least as many values (ROLLING_SEEDED, CURRENT_PAIR, THIN_PAIR)."""
    ref = {g: {k: stat(pick(runs, CURRENT_PAIR[1], g), k) for k in ("phi", "t_over_t0", "phi_std", "z_std")}
           for g in (0, 1, 4)}
    lines = ["| variant | " + " | ".join(f"{k} {'gamma 0' if g == 0 else '4 gamma_0'} ({kind} {v:g})"
                                          for k, g, v, kind in ROLLING_TARGETS) + " | summed distance | holds |",
             "|---" * (len(ROLLING_TARGETS) + 3) + "|"]
    def distance(mean, key, g, value, kind):
        if kind == "about":
            dist = abs(mean - value) / tolerance(ref[g][key], value)
            return dist, dist <= 1
        ok = mean < value if kind == "below" else mean > value
        return (0.0 if ok else abs(mean - value) / (0.1 * value)), ok

    def row(label, sweep, fields, seeds=1):
        """The table row of one variant; (summed distance, values held) or None while values (or
        their seeds) are out."""
        cells, total, held, complete = [], 0.0, 0, True
        for key, g, value, kind in ROLLING_TARGETS:
            s = stat(pick(runs, sweep, g, **fields), key)
            if not s.n:
                cells.append("-")
                complete = False
                continue
            dist, ok = distance(s.mean, key, g, value, kind)
            total += dist
            held += ok
            complete = complete and s.n >= seeds
            cells.append(f"{s.mean:.3f} ({dist:.1f})" + (f" [{s.n} of {seeds} seeds]" if s.n < seeds else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {total:.1f} | {held} of {len(ROLLING_TARGETS)} |"
                     if complete else f"| {label} | " + " | ".join(cells) + " | - | - |")
        return (total, held) if complete else None

    scores, missing, moved = {}, 0, []
    for label, sweep, fields in ROLLING_VARIANTS:
        score = row(label, sweep, fields)
        if sweep != CURRENT_PAIR[1]:
            for g in (0, 1, 4):
                for key in ("phi", "t_over_t0", "phi_std", "z_std"):
                    s, r = stat(pick(runs, sweep, g, **fields), key), ref[g][key]
                    if not s.n:
                        missing += 1
                    elif r.n and abs(s.mean - r.mean) > tolerance(r, r.mean):
                        moved.append(f"{label}: {key} at {g:g} gamma_0 ({r.mean:.3f} -> {s.mean:.3f})")
        if score:
            scores[label] = score
    # Stage 1, one seed per variant: is rolling resistance material, and which variant leads? Once
    # one value has moved beyond the tolerance it is material whatever the runs still out say, and
    # only the eight end values rank the variants: the verdict need not wait for gamma_0's.
    none = scores.get(ROLLING_VARIANTS[0][0])
    leader = leader_of(scores)
    if leader is None or (missing and not moved):
        verdict = f"waiting for runs ({missing} variant values not in yet)"
    elif not moved:
        verdict = "no variant moves any metric beyond the tolerance: rolling resistance is immaterial here, the law stays none"
        leader = None
    else:
        verdict = (f"one-seed leader: {leader} ({scores[leader][0]:.1f}, holds {scores[leader][1]}; none: {none[0]:.1f}, "
                   f"holds {none[1]}); picking the best of five noisy one-seed sums favours a lucky seed, so the choice "
                   "is made on three seeds, below")
    # How far one seed's summed distance strays: each variant has one seed, none has three.
    per_seed = []
    for seed in (1, 2, 3):
        got = [(stat([r for r in pick(runs, CURRENT_PAIR[1], g) if get(r["spec"], "powder.seed", 0) == seed], key),
                key, g, value, kind) for key, g, value, kind in ROLLING_TARGETS]
        if all(st.n for st, *_ in got):
            per_seed.append(sum(distance(st.mean, key, g, value, kind)[0] for st, key, g, value, kind in got))
    noise = ("None's seeds one at a time (what one seed's summed distance can stray): "
             + ", ".join(f"{d:.1f}" for d in per_seed) + ".\n\n") if per_seed else ""
    # The rolling law and the blade's thickness together, each pair on three seeds: both are free in
    # the paper, both move the end values, and either new default re-runs the study.
    lines.extend(["", "Rolling law and blade thickness together, each pair on seeds 1-3 (the current defaults first):", "",
                  lines[0], lines[1]])
    pairs = {CURRENT_PAIR[0]: row(*CURRENT_PAIR, {}, seeds=3), THIN_PAIR[0]: row(*THIN_PAIR, {}, seeds=3)}
    for label, (seeds_sweep, thin_sweep) in ROLLING_SEEDED.items():
        pairs[f"{label}, 0.2 mm blade"] = row(f"{label}, 0.2 mm blade", seeds_sweep, {}, seeds=3)
        pairs[f"{label}, 50 um blade"] = row(f"{label}, 50 um blade", thin_sweep, {}, seeds=3)
    sweep_of = {f"{label}, {blade}": sweep for label, sweeps in ROLLING_SEEDED.items()
                for blade, sweep in zip(("0.2 mm blade", "50 um blade"), sweeps)}
    retired = [label for label, score in pairs.items() if score is None and sweep_of.get(label) in ARCHIVED]
    if retired:
        lines.extend(["", "Retired, so left incomplete (`ARCHIVED` in `study.py`; at the former base, and the choice "
                      "below was made without them, by the rule): " + "; ".join(retired) + "."])
    immaterial = verdict.startswith("no variant")
    if leader is None and not immaterial:
        joint = "waiting for the one-seed runs (the leader's pairs decide)"
    elif leader is not None and leader not in ROLLING_SEEDED:
        joint = f"waiting: the one-seed leader {leader} has no three-seed sets yet (add them to ROLLING_SEEDED and study.py)"
    else:
        candidates = [CURRENT_PAIR[0], THIN_PAIR[0]] + ([f"{leader}, 0.2 mm blade", f"{leader}, 50 um blade"] if leader else [])
        if any(pairs[c] is None for c in candidates):
            joint = f"waiting for runs ({sum(pairs[c] is None for c in candidates)} of the {len(candidates)} pairs not complete)"
        else:
            current = pairs[CURRENT_PAIR[0]]
            best_pair = min(candidates, key=lambda v: pairs[v][0])
            won = best_pair != CURRENT_PAIR[0] and pairs[best_pair][0] < current[0] and pairs[best_pair][1] >= current[1]
            joint = (f"defaults: {best_pair}" if won else f"the defaults stay {CURRENT_PAIR[0]}") + \
                f" (best pair {best_pair}: {pairs[best_pair][0]:.1f}, holds {pairs[best_pair][1]}; current: {current[0]:.1f}, holds {current[1]})"
    verdict += f"**\n\n**Together: {joint}"
    return ("Rolling resistance against the paper's values at both ends (t0 = 3 d_max,0, V0, half width; one seed per\n"
            "variant, the reference's three, and the one-seed leader again on three; in brackets the distance:\n"
            "|ours - paper| / tolerance). Rule: `rolling_choice` in `report.py`, written before the runs finished\n"
            "(its two amendments, three seeds and the blade with the law, before the choice).\n\n" + "\n".join(lines) + "\n\n"
            + ("Moved beyond the tolerance: " + "; ".join(moved) + "\n\n" if moved else "") + noise + f"**{verdict}**\n")


def foreground(results):
    """The intervals (UTC, as datetimes) when other work ran in the foreground beside the study
    (results/foreground.csv, written by beside.sh)."""
    path = os.path.join(results, "foreground.csv")
    if not os.path.exists(path):
        return []
    parse = lambda t: datetime.datetime.fromisoformat(t.replace("Z", "+00:00"))  # noqa: E731
    return [(parse(r["start"]), parse(r["end"])) for r in csv.DictReader(open(path))]


def clean_wall(run, intervals):
    """True where the run's wall time is clean: no foreground work overlapped it."""
    job = run.get("job") or {}
    if not job.get("started") or not job.get("finished"):
        return False
    a = datetime.datetime.fromisoformat(job["started"].replace("Z", "+00:00"))
    b = datetime.datetime.fromisoformat(job["finished"].replace("Z", "+00:00"))
    return all(end <= a or start >= b for start, end in intervals)


def sleep_pairs(runs, intervals=()):
    """Issue 16, lever 5: each `sleep-on` run against its twin in `reference-none` (same gamma, seed and base, both
    1 thread beside one other study job). Returns the markdown of the per-seed pairs and of the bias
    (mean paired difference +- its standard error) against the seed spread of the reference at that gamma."""
    keys = (("phi", "<Phi_t>", "{:+.4f}"), ("phi_std", "std Phi_t", "{:+.4f}"), ("t_over_t0", "t / t0", "{:+.3f}"),
            ("z_std", "std z_int / d_max,0", "{:+.3f}"))

    def forces(r):
        return sum(s.get("forces", 0.0) for s in r["metrics"]["run"].get("stages", []))

    groups = {}
    same_work = [r["wall_time"] for r in pick(runs, "reference-none", 1.0)]
    spread = (f"the reference's gamma_0 runs took from {min(same_work):,.0f} to {max(same_work):,.0f} s, depending "
              "on what ran beside them" if len(same_work) > 1 else "they depend on what runs beside them")
    out = ["Sleep on against off, paired per seed (the `sleep-on` sweep against `reference-none`, both without rolling resistance; 1 thread each, "
           f"each beside one other study job). The wall times here do not measure sleeping's speed ({spread}); "
           "it is measured idle in `bench/results/paper-sleep-42000/`.\n",
           "| gamma / gamma_0 | seed | steps on / off | wall on / off [s] | forces on / off [s] | on / off (wall) |"
           + "".join(f" {label} on / off |" for _, label, _ in keys),
           "|---|---|---|---|---|---|" + "---|" * len(keys)]
    for on in sorted(pick(runs, "sleep-on"), key=lambda r: (r["gamma"], r["seed"])):
        twins = [r for r in pick(runs, "reference-none", on["gamma"]) if r["seed"] == on["seed"]]
        if not twins:
            continue
        off = twins[0]
        clean = clean_wall(on, intervals) and clean_wall(off, intervals)
        groups.setdefault(on["gamma"], []).append((on, off, clean))
        cells = "".join(f" {on[k]:.4f} / {off[k]:.4f} |" for k, _, _ in keys)
        mark = "" if clean else " (beside other work)"
        out.append(f"| {on['gamma']:g} | {on['seed']} | {on['steps']:,} / {off['steps']:,} | {on['wall_time']:.0f} / "
                   f"{off['wall_time']:.0f}{mark} | {forces(on):.0f} / {forces(off):.0f} | {on['wall_time'] / off['wall_time']:.3f} |{cells}")
    # Sleeping changes the trajectory from the first sleeper on, so a pair is two realisations of
    # one powder: both arms estimate the seed-to-seed spread. With 3 seeds one arm's estimate is
    # rough (its chi-square has 2 degrees of freedom), so the spread of both arms pooled is shown too.
    out += ["", "| gamma / gamma_0 | pairs | wall on / off (mean of the clean pairs) | quantity | seed std (reference) "
            "| seed std (both arms pooled) | bias of sleeping | / its std error | / seed std (reference) | / seed std (pooled) |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    def ratio_of(x, y):
        return abs(x) / y if y == y and y > 0 else float("nan")

    for g, pairs in sorted(groups.items()):
        ratios = [on["wall_time"] / off["wall_time"] for on, off, clean in pairs if clean]
        ratio = f"{statistics.mean(ratios):.3f} ({len(ratios)})" if ratios else "- (none clean)"
        for k, label, fmt in keys:
            diffs = [on[k] - off[k] for on, off, _ in pairs]
            floor = Stat([r[k] for r in pick(runs, "reference-none", g)]).sd  # every reference seed, not only the paired ones
            arm_on = Stat([on[k] for on, _, _ in pairs]).sd
            pooled = ((floor ** 2 + arm_on ** 2) / 2) ** 0.5 if len(pairs) > 1 else float("nan")
            bias = statistics.mean(diffs)
            se = statistics.stdev(diffs) / len(diffs) ** 0.5 if len(diffs) > 1 else float("nan")
            out.append(f"| {g:g} | {len(pairs)} | {ratio} | {label} | {floor:.4f} | {pooled:.4f} | {fmt.format(bias)} +- {se:.4f} "
                       f"| {ratio_of(bias, se):.2f} | {ratio_of(bias, floor):.2f} | {ratio_of(bias, pooled):.2f} |")
    return "\n".join(out) + "\n", sum(len(p) for p in groups.values())


# The paper's section 3 values at gamma = 0 (x index 0) and 4 gamma_0 (index 3), t0 = 3 d_max,0:
# (index, value, marker): "*" about, "v" an upper bound, "^" a lower bound. <z_int> = (t / t0) x 3 d_max,0.
PAPER_ENDS = {"phi": [(0, 0.60, "*"), (3, 0.40, "v")], "phi_std": [(0, 0.025, "*"), (3, 0.075, "*")],
              "z": [(0, 0.9 * 3, "*"), (3, 0.7 * 3, "*")], "z_std": [(0, 0.20, "*"), (3, 0.60, "^")]}


def kept_particles(run):
    """A run's final particles (study.py keeps them as particles.csv.gz: id,x,y,z,r), as (x, y, z, r)."""
    with gzip.open(os.path.join(run["folder"], "particles.csv.gz"), "rt") as f:
        next(f)
        for line in f:
            _, x, y, z, r = (float(v) for v in line.split(","))
            yield x, y, z, r


def layer_along_x(run, strip=0.25e-3):
    """The powder the blade left in each strip along x of the bed: particle volume per unit area
    (each sphere counted whole in the strip of its centre) over t0; x from the bed's start."""
    length = get(run["spec"], "bed.length", 5e-3)
    width = get(run["spec"], "bed.width", 1e-3)
    n = int(round(length / strip))
    volume = [0.0] * n
    for x, _, _, r in kept_particles(run):
        i = int(x // strip)
        if 0 <= i < n:
            volume[i] += 4.0 / 3.0 * math.pi * r ** 3
    return [(i + 0.5) * strip for i in range(n)], [v / (strip * width * run["t0"]) for v in volume]


def along_x(runs, outdir, plt):
    groups = [("reference-21000", None, "21,000 particles"), ("reference-none", None, "42,000 particles (reference)"),
              ("reservoir-depth", 63000, "63,000 particles")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.6), sharey=True, sharex=True)
    drawn = False
    for ax, g in zip(axes, (0.0, 1.0, 4.0)):
        for color, (sweep, particles, label) in zip(("C0", "C1", "C2"), groups):
            group = [r for r in pick(runs, sweep, g) if particles is None or get(r["spec"], "powder.particles") == particles]
            group = [r for r in group if abs(r["t0"] - 150e-6) < 1e-9 and os.path.exists(os.path.join(r["folder"], "particles.csv.gz"))]
            if not group:
                continue
            curves = [layer_along_x(r) for r in group]
            xs = curves[0][0]
            mean = [statistics.mean(c[1][i] for c in curves) for i in range(len(xs))]
            ax.plot([x * 1e3 for x in xs], mean, marker=".", color=color, label=f"{label} ({len(group)} seed{'s' if len(group) > 1 else ''})")
            drawn = True
        ax.axvspan(1, 4, color="0.9", zorder=0)
        ax.set_title(f"gamma = {g:g} gamma_0", fontsize=9)
        ax.set_xlabel("x along the bed [mm] (grey: the measured window)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[0].set_ylabel("powder volume per area / t0")
    made = [save(fig, outdir, "along-x", "The layer along the bed, in 0.25 mm strips (each sphere whole in its centre's strip; no rolling resistance)")] if drawn else []
    plt.close(fig)
    return made


def gamma_label(g):
    return "gamma 0" if g == 0 else f"{g:g} gamma_0"


def top_views(runs, outdir, plt, name, lines, gammas=(0.0, 4.0), seed=1):
    """The layer seen from above, one row per line of a figure and one column per gamma, on one
    seed: each kept particle over the bed as a disc coloured by its height above the substrate,
    so the eye sees what a bare fraction or a thin mean height is made of (patches or a sparse
    single layer)."""
    from matplotlib.collections import EllipseCollection
    cells = []
    for label, sweep, fields in lines:
        row = []
        for g in gammas:
            found = [r for r in pick(runs, sweep, g, **fields) if r["seed"] == seed
                     and os.path.exists(os.path.join(r["folder"], "particles.csv.gz"))]
            row.append(found[0] if found else None)
        cells.append((label, row))
    if not any(r for _, row in cells for r in row):
        return []
    fig, axes = plt.subplots(len(cells), len(gammas), figsize=(7.5 * len(gammas), 1.25 * len(cells) + 0.7), squeeze=False)
    shown = None
    for (label, row), ax_row in zip(cells, axes):
        for run, g, ax in zip(row, gammas, ax_row):
            ax.set_aspect("equal")
            if run is None:
                ax.set_title(f"{label}, {gamma_label(g)}: not run yet", fontsize=8)
                ax.set_axis_off()
                continue
            length = get(run["spec"], "bed.length", 5e-3)
            width = get(run["spec"], "bed.width", 1e-3)
            points = sorted((z, x, y, r) for x, y, z, r in kept_particles(run) if 0 <= x <= length)  # highest on top
            # Discs at their true size (units "xy": widths in the axes' data units, mm).
            d = [2e3 * p[3] for p in points]
            shown = EllipseCollection(d, d, [0.0] * len(d), units="xy", offsets=[(p[1] * 1e3, p[2] * 1e3) for p in points],
                                      offset_transform=ax.transData, cmap="viridis", linewidths=0)
            shown.set_array([(p[0] + run["t0"]) * 1e6 for p in points])
            shown.set_clim(0, 1.6 * run["t0"] * 1e6)
            ax.add_collection(shown)
            ax.set_xlim(0, length * 1e3)
            ax.set_ylim(0, width * 1e3)
            ax.set_title(f"{label}, {gamma_label(g)}, seed {seed}: t/t0 {run['t_over_t0']:.2f}, "
                         f"<Phi_t> {run['phi']:.2f}, bare {run['bare']:.0%}", fontsize=8)
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("x along the bed [mm] (the blade moves to +x; window 1-4 mm)", fontsize=8)
    fig.tight_layout(rect=(0, 0, 0.93, 0.94))
    if shown is not None:
        bar = fig.colorbar(shown, ax=list(axes.flat), fraction=0.02, pad=0.01)
        bar.set_label("height above the substrate [um]", fontsize=8)
    fig.suptitle(f"The layer from above: {name}", fontsize=10)
    path = os.path.join(outdir, f"top-{name}.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [path]


def width_check(runs):
    """Does half the width move the reference? Per gamma and metric: both widths' mean +- seed std,
    the difference and its size in units of the seed std of both widths pooled."""
    out = ["| gamma / gamma_0 | quantity | 5 x 1 mm (42,000 particles) | 5 x 0.5 mm (21,000) | half - full | / pooled seed std |",
           "|---|---|---|---|---|---|"]
    have = False
    for g in (0, 0.25, 1, 4):
        for key, label, fmt in (("phi", "<Phi_t>", "{:.3f}"), ("phi_std", "std Phi_t", "{:.4f}"),
                                ("t_over_t0", "t / t0", "{:.3f}"), ("z_std", "std z_int / d_max,0", "{:.3f}")):
            a, b = stat(pick(runs, "reference", g), key), stat(pick(runs, "reference-half-width", g), key)
            if not b.n:
                continue
            have = True
            pooled = math.sqrt((a.sd ** 2 + b.sd ** 2) / 2) if a.n > 1 and b.n > 1 else float("nan")
            d = b.mean - a.mean if a.n else float("nan")
            out.append(f"| {g:g} | {label} | {a.text(fmt)} | {b.text(fmt)} | {('+' if d >= 0 else '') + fmt.format(d) if d == d else '-'} | "
                       + (f"{d / pooled:+.1f}" if pooled == pooled and pooled > 0 else "-") + " |")
    return "\n".join(out) + "\n" if have else ""


def save(fig, outdir, name, title):
    """Titles, lays out and writes a figure as outdir/name.png; returns the path."""
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = os.path.join(outdir, f"{name}.png")
    fig.savefig(path, dpi=110)
    return path


def gamma_axis(ax):
    """The x axis of every figure against gamma: the four surface energies, evenly spaced."""
    ax.set_xticks(range(4))
    ax.set_xticklabels(["0", "0.25", "1", "4"])
    ax.set_xlabel("gamma / gamma_0")
    ax.grid(alpha=0.3)


def errorbars(ax, points, label):
    """(x index, Stat) points with seed-std error bars; those without runs are left out."""
    pts = [(i, st) for i, st in points if st.n]
    if pts:
        ax.errorbar([i for i, _ in pts], [st.mean for _, st in pts], yerr=[st.sd if st.sd == st.sd else 0.0 for _, st in pts],
                    marker="o", capsize=3, label=label)


def alternative_metrics(runs, outdir, plt):
    """The paper's "alternative metrics" figure: (a) at t0 = 4 d_max,0 the mean packing by other
    volumes (Phi_t, Phi_t0, the sub-layers [0, d], [d, 2d], [2d, 3d] with d = d_max,0) and the
    packing after settling (the scene's reservoir; the deep bed), against gamma; (b) <z_int> for
    each nominal thickness. Paper's stated values as stars."""
    xs = [0, 0.25, 1, 4]
    t4 = lambda g: pick(runs, "layer-thickness-4dmax", g)  # noqa: E731
    series_a = [("<Phi_t>", lambda g: stat(t4(g), "phi")), ("<Phi_t0>", lambda g: stat(t4(g), "phi_t0"))]
    series_a += [(f"sub-layer {span}", (lambda i: lambda g: stat(t4(g), "sublayers", i))(i))
                 for i, span in enumerate(("[0, d]", "[d, 2d]", "[2d, 3d]"))]
    series_a += [("reservoir after settling (t0 = 4 d_max,0 run)", lambda g: stat(t4(g), "reservoir")),
                 ("deep bed, middle half (bulk-packing)", lambda g: stat(pick(runs, "bulk-packing", g), "bulk"))]
    series_b = [(f"t0 = {k} d_max,0", (lambda k: lambda g: stat(
        [r for r in runs if r["sweep"] == "layer-thickness" and abs(r["t0"] - k * D_MAX0) < 1e-12 and abs(r["gamma"] - g) < 1e-9], "z"))(k))
        for k in (1, 2)]
    series_b += [("t0 = 3 d_max,0 (reference, half width)", lambda g: stat(pick(runs, "reference-half-width", g), "z")),
                 ("t0 = 4 d_max,0", lambda g: stat(t4(g), "z"))]
    if not any(f(g).n for _, f in series_a[:5] + series_b for g in xs):
        return []
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2))
    for ax, series in zip(axes, (series_a, series_b)):
        for label, f in series:
            errorbars(ax, [(i, f(g)) for i, g in enumerate(xs)], label)
        gamma_axis(ax)
    # gamma 0: sub-layers ~0.56, 0.62, 0.62 and <Phi_t> ~0.58; settling 0.62 and 0.54; [d, 2d] at 4 gamma_0
    # 0.46; 4 gamma_0: <z_int> ~3.1 d_max,0.
    axes[0].plot([0, 0, 0, 3, 3], [0.56, 0.62, 0.58, 0.54, 0.46], "k*", markersize=10, fillstyle="none", label="paper (about)")
    axes[1].plot([3], [3.1], "k*", markersize=10, fillstyle="none", label="paper (about)")
    axes[0].set_ylabel("mean packing fraction")
    axes[0].set_title("(a) t0 = 4 d_max,0: packing by volume", fontsize=9)
    axes[1].set_ylabel("<z_int> / d_max,0")
    axes[1].set_title("(b) mean surface height per nominal thickness", fontsize=9)
    # Below the axes: the seven series fill the panel at every height.
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    # Room above the t0 = 4 d_max,0 line, so that the legend does not hide the paper's 4 gamma_0 point.
    axes[1].set_ylim(0, 5.2)
    axes[1].legend(fontsize=7, loc="upper right", ncol=2)
    path = save(fig, outdir, "alternative-metrics", "Alternative metrics (the paper's figure at t0 = 4 d_max,0; half width; error bars: seed std)")
    plt.close(fig)
    return [path]


def continuity(runs, outdir, plt):
    """The substrate seen from above against the nominal thickness, one line per gamma (half width),
    with the two readings of the statements table and where the paper calls each layer continuous."""
    fig, ax = plt.subplots(figsize=(6, 4))
    drawn = False
    for g, onset, colour in ((0, 2, "C0"), (0.25, 2, "C1"), (1, 3, "C2"), (4, 4, "C3")):
        pts = [(n, b) for n, b in continuous_from(runs, g) if b.n]
        if not pts:
            continue
        drawn = True
        ax.errorbar([n for n, _ in pts], [max(b.mean, 1e-5) for _, b in pts], yerr=[b.sd if b.sd == b.sd else 0.0 for _, b in pts],
                    marker="o", capsize=3, color=colour, label=f"gamma = {g:g} gamma_0")
        ax.plot([onset], [CONTINUOUS_BARE], marker="*", color=colour, markersize=12, fillstyle="none", ls="none",
                label="paper: continuous from here" if g == 0 else None)
    if not drawn:
        plt.close(fig)
        return []
    ax.axhline(MONOLAYER_BARE, color="k", ls="--", lw=0.8)
    ax.text(1.02, MONOLAYER_BARE * 1.1, "a dense single layer of equal spheres", fontsize=7)
    ax.axhline(CONTINUOUS_BARE, color="k", ls=":", lw=0.8)
    ax.text(1.02, CONTINUOUS_BARE * 1.1, f"{CONTINUOUS_BARE:.0%}: our reading of 'a few blank spots'", fontsize=7)
    ax.set_yscale("log")
    ax.set_xticks([1, 2, 3, 4])
    ax.set_xlabel("nominal layer thickness t0 / d_max,0")
    ax.set_ylabel("bare substrate fraction (seen from above)")
    ax.legend(fontsize=7, loc="lower left")
    out = [save(fig, outdir, "continuity", "Where the layer becomes continuous (half width)")]
    plt.close(fig)
    return out


def figures(runs, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(outdir, exist_ok=True)
    xs = [0, 0.25, 1, 4]
    quantities = [("phi", "<Phi_t>"), ("phi_std", "std Phi_t"), ("z", "<z_int> / d_max,0"), ("z_std", "std z_int / d_max,0")]
    ref = ("reference-half-width", "reference (half width)", {})  # the Tier 2 figures are at half width
    groups = {
        "reference": [("reference", "reference", {})],
        "material": [ref, ("friction-1.5x", "mu x 1.5", {}), ("restitution-1.5x", "c_COR x 1.5", {}),
                     ("stiffness-4x", "k_N x 4", {}), ("stiffness-4x-4g0", "k_N x 4", {})],
        "layer-thickness": [("layer-thickness", f"t0 = {k} d_max,0", {"bed__nominal_thickness": k * D_MAX0}) for k in (1, 2)]
        + [ref, ("layer-thickness-4dmax", "t0 = 4 d_max,0 (28,000 particles)", {})],
        "blade-speed": [ref, ("blade-speed-10x", "10 V0", {"contact__friction": 0.4}), ("blade-speed-10x", "10 V0, 2 mu", {"contact__friction": 0.8})],
        # The paper's pair. The 50 um blade runs, from before the rolling default, are in
        # results/rolling.md and sensitivity.md against the reference of their day.
        "blade-adhesion": [ref, ("blade-no-adhesion", "gamma_B = 0", {})],
    }
    made = []
    for name, lines in list(groups.items()) + [("substrate", None)]:
        fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
        series = []
        if lines is None:  # gamma_B = 0; gamma_W as a fraction of gamma, mu_W
            series.append(("blade-no-adhesion", "gamma_W = gamma", lambda g: pick(runs, "blade-no-adhesion", g)))
            for frac in (0.5, 0.25, 0.0):
                for mw in (0.4, 0.8):
                    label = f"gamma_W = {'gamma/' + str(int(1 / frac)) if frac else '0'}, mu_W = {mw:g}"
                    series.append((None, label, (lambda f, m: lambda g: [r for r in runs if r["sweep"].startswith("substrate-")
                                                                         and abs(r["gamma"] - g) < 1e-9
                                                                         and abs(get(r["spec"], "substrate.surface_energy", -1) - f * g * GAMMA0) < 1e-15
                                                                         and get(r["spec"], "substrate.friction") == m])(frac, mw)))
        else:
            seen = set()
            for sweep, label, fields in lines:
                if label in seen:  # stiffness-4x-4g0 continues the k_N x 4 line
                    prev = series[-1]
                    series[-1] = (prev[0], label, (lambda a, b: lambda g: a(g) + b(g))(prev[2], (lambda s, f: lambda g: pick(runs, s, g, **f))(sweep, fields)))
                    continue
                seen.add(label)
                series.append((sweep, label, (lambda s, f: lambda g: pick(runs, s, g, **f))(sweep, fields)))
        drawn = False
        for _, label, runs_at in series:
            pts = [(x, stat(runs_at(x), q)) for x in xs for q, _ in quantities[:1]]
            if not any(s.n for _, s in pts):
                continue
            drawn = True
            for ax, (q, ylabel) in zip(axes, quantities):
                px, py, pe = [], [], []
                for i, x in enumerate(xs):
                    s = stat(runs_at(x), q)
                    if s.n:
                        px.append(i)
                        py.append(s.mean)
                        pe.append(s.sd if s.sd == s.sd else 0.0)
                ax.errorbar(px, py, yerr=pe, marker="o", capsize=3, label=label)
                ax.set_ylabel(ylabel)
        if name == "reference" and drawn:
            # What the paper states at both ends (t0 = 3 d_max,0, V0): "about" values as stars, bounds as
            # triangles pointing the way the bound goes (<Phi_t> below 0.40, std z_int above 0.6).
            for ax, (q, _) in zip(axes, quantities):
                for i, value, marker in PAPER_ENDS[q]:
                    ax.plot([i], [value], "k" + marker, markersize=10, fillstyle="none",
                            label="paper (stars: about; triangles: bounds)" if q == "phi" and i == 0 else None)
        for ax in axes:
            gamma_axis(ax)
        if drawn:
            axes[0].legend(fontsize=7)
            made.append(save(fig, outdir, name, f"Meier et al. (2019) section 3 with recoat: {name} (error bars: seed std)"))
        plt.close(fig)
    # The powder left along the bed (x), per run group: is the layer uniform from the blade's start to
    # the bed's end, or does it thin where the reservoir runs dry? (reference against reservoir-depth)
    made += along_x(runs, outdir, plt)
    # The blade-speed figure's lines from above: at 10 V0 the 4 gamma_0 layer is carried off in patches.
    made += top_views(runs, outdir, plt, "blade-speed", [("V0 (reference, half width)", "reference-half-width", {}),
                                                         ("10 V0", "blade-speed-10x", {"contact__friction": 0.4}),
                                                         ("10 V0, 2 mu", "blade-speed-10x", {"contact__friction": 0.8})])
    # The substrate figure at 4 gamma_0 from above: below gamma_W = gamma the layer goes, and comes
    # back at gamma/2 without rolling resistance (substrate-4g0-why).
    half, quarter = 2 * GAMMA0, GAMMA0  # gamma_W at 4 gamma_0
    made += top_views(runs, outdir, plt, "substrate", [
        ("gamma_W = gamma (blade-no-adhesion)", "blade-no-adhesion", {}),
        ("gamma_W = gamma/2", "substrate-4g0", {"substrate__surface_energy": half, "substrate__friction": 0.4}),
        ("gamma_W = gamma/2, 2 mu", "substrate-4g0", {"substrate__surface_energy": half, "substrate__friction": 0.8}),
        ("gamma_W = gamma/4", "substrate-4g0", {"substrate__surface_energy": quarter, "substrate__friction": 0.4}),
        ("gamma_W = 0", "substrate-4g0", {"substrate__surface_energy": 0.0, "substrate__friction": 0.4}),
        ("gamma_W = gamma/2, no rolling resistance", "substrate-4g0-why", {})], gammas=(4.0,))
    made += alternative_metrics(runs, outdir, plt)
    made += continuity(runs, outdir, plt)
    # The bulk packing of a deep settled bed (and the paper scene's reservoir) against the paper's two values.
    bulk = [(i, stat(pick(runs, "bulk-packing", x), "bulk")) for i, x in enumerate(xs)]
    reservoir = [(i, stat(pick(runs, "reference", x), "reservoir")) for i, x in enumerate(xs)]
    if any(st.n for _, st in bulk):
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        for points, label in ((bulk, "deep bed, middle half (bulk-packing)"), (reservoir, "paper scene's reservoir (reference)")):
            errorbars(ax, points, label)
        ax.plot([0, 3], [0.62, 0.54], "k*", markersize=11, label="paper (62 %, 54 %)")
        gamma_axis(ax)
        ax.set_ylabel("packing fraction after settling")
        ax.legend(fontsize=7)
        made.append(save(fig, outdir, "bulk-packing", "Bulk packing after settling (error bars: seed std)"))
        plt.close(fig)
    # A figure none of whose runs are in (after a change of defaults) is removed, not left over from
    # the runs of another base to pass for the current one.
    for name in os.listdir(outdir):
        path = os.path.join(outdir, name)
        if name.endswith(".png") and path not in made:
            os.remove(path)
            print(f"report: {name} removed: none of its runs are in", file=sys.stderr)
    return made


def embed(path, block, text):
    """Rewrites the lines between <!-- BLOCK:begin --> and <!-- BLOCK:end --> in path with text."""
    doc = open(path).read()
    begin, end = f"<!-- {block}:begin -->", f"<!-- {block}:end -->"
    if begin not in doc or end not in doc:
        return
    head, rest = doc.split(begin, 1)
    tail = rest.split(end, 1)[1]
    with open(path + ".part", "w") as f:
        f.write(head + begin + "\n" + text.rstrip("\n") + "\n" + end + tail)
    os.replace(path + ".part", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=os.path.join(HERE, "results"))
    ap.add_argument("--figures", default=os.path.join(HERE, "figures"))
    ap.add_argument("--base", default=REFERENCE, help="study.py's --base (the tests' tiny study has its own)")
    ap.add_argument("--deep-bed", default=DEEP_BED, help="study.py's --deep-bed")
    ap.add_argument("--recoat", default=os.path.join(HERE, "..", "..", "build", "runner", "recoat"),
                    help="the runner that re-measures runs the engine read at other resolutions than the study's (results/remeasured.json keeps them)")
    ap.add_argument("--readme", default="auto",
                    help="the README whose statements block is rewritten (default: this study's when --results is its own; '' for none)")
    a = ap.parse_args()
    if a.readme == "auto" and os.path.abspath(a.results) != os.path.join(HERE, "results"):
        a.readme = ""  # a tiny study elsewhere (the tests) leaves the real README alone
    runs = load(a.results, a.recoat)
    # A run counts for a sweep only if it is one of the sweep's combinations as the study stands
    # (a run made before a base change, e.g. the 21,000-particle reference, is kept under the
    # archived sweep that reproduces it, `reference-21000`, and left out of `reference`).
    current = current_runs(a.base, a.deep_bed)
    strays = [r for r in runs if current.get(r["sha"]) != r["sweep"]]
    if strays:
        names = sorted({r["sweep"] for r in strays})
        print(f"report: {len(strays)} runs that are no combination of their sweep as it stands (left out): {', '.join(names)}",
              file=sys.stderr)
        runs = [r for r in runs if current.get(r["sha"]) == r["sweep"]]
    write_csv(runs, os.path.join(a.results, "all-runs.csv"))
    rows = statements(runs)
    with open(os.path.join(a.results, "statements.md"), "w") as f:
        f.write("| the paper states | paper | recoat | verdict |\n|---|---|---|---|\n")
        for text, paper, ours, verdict in rows:
            f.write(f"| {text} | {paper} | {ours} | {verdict} |\n")
        cell = wanted_resolution({})["profile_cell"]
        f.write("\n[c]: a statement the defaults are chosen on, so not an independent test of the model: the surface-profile\n"
                f"cell ({cell * 1e6:g} um) on all of these but std Phi_t at gamma 0 (calibrate_profile.py, calibration.md), the rolling law and the blade's\n"
                "thickness on all eight (results/rolling.md).\n")
    def matching(fields):  # pick()'s keyword fields as spec paths
        return ", ".join(f"{k.replace('__', '.')} = {v:g}" for k, v in fields.items())

    with open(os.path.join(a.results, "sensitivity.md"), "w") as f:
        f.write("Each run against the reference sweep at its gamma and bed width (shift in units of that reference's seed std); "
                + "".join(f"`{k}` against `{sweep}` ({matching(fields)}, its seeds; study.YARDSTICK). " for k, (sweep, fields) in YARDSTICK.items()) + "\n\n"
                "| sweep | gamma / gamma_0 | varied | <Phi_t> | t / t0 | std z_int / d_max,0 | std Phi_t |\n"
                "|---|---|---|---|---|---|---|\n")
        for row in sensitivity(runs):
            f.write("| " + " | ".join(row) + " |\n")
    readme = os.path.join(HERE, "README.md") if a.readme == "auto" else a.readme
    if readme and os.path.exists(readme):
        embed(readme, "statements", open(os.path.join(a.results, "statements.md")).read())
    width = width_check(runs)
    if width:
        open(os.path.join(a.results, "width.md"), "w").write(width)
        if readme and os.path.exists(readme):
            embed(readme, "width", width)
    open(os.path.join(a.results, "rolling.md"), "w").write(rolling_choice(runs))
    text, pairs = sleep_pairs(runs, foreground(a.results))
    if pairs:
        open(os.path.join(a.results, "sleep.md"), "w").write(text)
    made = figures(runs, a.figures)
    held = sum(1 for r in rows if r[3] == "holds")
    open_ = sum(1 for r in rows if r[3] == "-")
    print(f"report: {len(runs)} runs; {len(rows)} statements: {held} hold, {len(rows) - held - open_} do not, {open_} not run yet; "
          f"{len(made)} figures in {a.figures}")


if __name__ == "__main__":
    main()
