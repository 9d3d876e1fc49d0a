#!/usr/bin/env python3
"""The paper's study (Meier et al. 2019, section 3) through the product: one `recoat-client sweep`
per figure against a recoat-server, resumable on any machine from what is committed here.

    python3 studies/meier2019/study.py run [--server URL] [--only NAME,...] [--tier 1|2|all]
    python3 studies/meier2019/study.py list          # the sweeps and how many of their runs are done
    python3 studies/meier2019/study.py sync          # copy runs one sweep made into every other sweep with that physics

`run` starts a local recoat-server (build/server/recoat-server, data in studies/meier2019/.data,
one job at a time on all cores, or --workers N at once) unless --server names one (a
Slurm-backed server fans the sweeps out over a cluster). For each sweep it writes results/SWEEP.csv from the runs already in
results/runs/ and calls `recoat-client sweep ... -o results/SWEEP.csv --resume`, so finished runs
are kept and only missing ones are submitted. While a sweep runs, every job that succeeds is
saved at once as results/runs/SPEC_SHA256/ (metrics.json, spec.json, job.json and the final
particles as id,x,y,z,r in particles.csv.gz, for re-measuring without simulating): commit that
folder as runs land, and a later session resumes where this one stopped.
"""
import argparse
import gzip
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.dirname(HERE))
from run_local import set_path  # noqa: E402  (one setter of a dotted spec path)
RESULTS = os.path.join(HERE, "results")  # --results moves it (the tests run a tiny study elsewhere)
RUNS = os.path.join(RESULTS, "runs")
GAMMA0 = 1e-4  # [J/m^2]
GAMMAS = [0.0, 0.25 * GAMMA0, GAMMA0, 4 * GAMMA0]
REFERENCE = os.path.join(ROOT, "examples", "paper-reference.json")
DEEP_BED = os.path.join(ROOT, "examples", "deep-bed.json")  # the packing kind: bulk packing far from any wall


def gammas(values):
    return ",".join(repr(g) for g in values)


# Tier 2 and the rolling sweeps run at half the paper's width (5 x 0.5 mm, periodic in y; half the
# particles for the same reservoir depth), each against `reference-half-width`, the reference re-run
# at that width with its 3 seeds: a paper-scale run is about a worker-hour (4 gamma_0 about 1.4), and
# at full width these ~70 runs alone would take ~11 sessions of 2 workers. `report.py` shows that the
# width moves the reference's metrics by how much against the seed spread (results/width.md).
HALF_WIDTH = 0.5e-3  # [m]


# The choice of a default is made on these: 4 gamma_0 (the longer runs) first, then gamma 0.
BOTH_ENDS_THREE_SEEDS = [("contact.surface_energy", gammas([4 * GAMMA0, 0.0])), ("powder.seed", "1,2,3")]


# name, tier, base spec changes, --vary arguments[, base spec]. The base is examples/paper-reference.json
# (or --base) unless a fifth entry names another. Tier 1 and 2 are the paper's runs; tier 3 the
# sensitivities the paper leaves open (rolling resistance) and the suspects for the 4 gamma_0 height.
SWEEPS = [
    ("reference", 1, {}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")]),
    ("reference-half-width", 2, {}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")]),
    ("friction-1.5x", 2, {"contact.friction": 0.6}, [("contact.surface_energy", gammas(GAMMAS))]),
    ("restitution-1.5x", 2, {"contact.restitution": 0.6}, [("contact.surface_energy", gammas(GAMMAS))]),
    # k_N x 4 of the paper's stiffness rule (0.05 N/m up to gamma_0, 0.2 N/m at 4 gamma_0).
    ("stiffness-4x", 2, {"contact.stiffness": 0.2}, [("contact.surface_energy", gammas(GAMMAS[:3]))]),
    ("stiffness-4x-4g0", 2, {"contact.stiffness": 0.8, "contact.surface_energy": 4 * GAMMA0}, [("powder.seed", "1")]),
    ("layer-thickness", 2, {}, [("bed.nominal_thickness", "5e-05,0.0001"), ("contact.surface_energy", gammas(GAMMAS))]),
    # t0 = 4 d_max,0: a third more dose than t0 = 3 d_max,0, so a deeper reservoir (RESERVOIR_PARTICLES x 4/3).
    ("layer-thickness-4dmax", 2, {"bed.nominal_thickness": 2e-4, "powder.particles": 56000},
     [("contact.surface_energy", gammas(GAMMAS))]),
    ("blade-speed-10x", 2, {"blade.speed": 0.1}, [("contact.surface_energy", gammas(GAMMAS)), ("contact.friction", "0.4,0.8")]),
    ("blade-no-adhesion", 2, {"blade.surface_energy": 0.0}, [("contact.surface_energy", gammas(GAMMAS))]),
    # Seeds 2 and 3 where one seed says least: at 4 gamma_0 a tenth of the substrate shows or more,
    # and Tier 1's seeds spread 8-40 times more there than at gamma 0 (README, "Tier 1 at 4 gamma_0").
    # report.py pools them with their sweep's seed 1 (SEEDS_OF).
    ("blade-speed-10x-4g0-seeds", 2, {"blade.speed": 0.1, "contact.surface_energy": 4 * GAMMA0},
     [("contact.friction", "0.4,0.8"), ("powder.seed", "2,3")]),
    ("blade-no-adhesion-4g0-seeds", 2, {"blade.surface_energy": 0.0, "contact.surface_energy": 4 * GAMMA0},
     [("powder.seed", "2,3")]),
] + [
    # gamma_B = 0; gamma_W in {gamma/2, gamma/4, 0} x mu_W in {mu, 2 mu}, per gamma (gamma_W follows it).
    (f"substrate-{label}", 2, {"blade.surface_energy": 0.0, "contact.surface_energy": g},
     [("substrate.surface_energy", gammas(sorted({g / 2, g / 4, 0.0}, reverse=True))), ("substrate.friction", "0.4,0.8")])
    for label, g in (("0", 0.0), ("0.25g0", 0.25 * GAMMA0), ("g0", GAMMA0), ("4g0", 4 * GAMMA0))
] + [
    # The bulk packing the paper compares with Yang (2000): a settled bed ~1 mm deep, read in its middle half.
    ("bulk-packing", 2, {}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")], DEEP_BED),
    # Rolling resistance, unknown in the paper (docs/model.md 14.1): the viscous law over 4C's range of
    # eta_R (2e-4 to 6e-4 s) and the spring law over mu_R 0.05-0.2, on gamma 0, gamma_0 and 4 gamma_0
    # (gamma 0 since 2026-12-22: a default is chosen from these, and gamma 0 is where Tier 1 fits
    # the paper best), for every surface; at half width, against `reference-half-width`.
    ("rolling-viscous", 3, {"contact.rolling.law": "viscous"},
     [("contact.rolling.viscous_coefficient", "0.0002,0.0006"), ("contact.surface_energy", gammas(GAMMAS[:1] + GAMMAS[2:]))]),
    ("rolling-spring", 3, {"contact.rolling.law": "spring"},
     [("contact.rolling.friction", "0.05,0.1,0.2"), ("contact.surface_energy", gammas(GAMMAS[:1] + GAMMAS[2:]))]),
    # The leader of the one-seed sweeps at both ends, with the reference's other two seeds: one
    # seed's summed distance to the paper strays by ~1 (the reference's seeds: 6.6, 7.6, 8.7), and
    # the lead over none was 0.1, so the choice is made on three seeds (report.py, rolling_choice).
    # Seed 1 is rolling-viscous's run, copied. 4 gamma_0 first: the longer runs.
    ("rolling-viscous-seeds", 3, {"contact.rolling.law": "viscous", "contact.rolling.viscous_coefficient": 2e-4},
     BOTH_ENDS_THREE_SEEDS),
    # The blade's thickness is the other free parameter that moves the end values (blade-thin, below:
    # 50 um lifts the 4 gamma_0 layer, where the viscous law lowers it), and either default re-runs the
    # whole study: so both are chosen at once, among the four pairs, on three seeds at both ends
    # (report.py, rolling_choice). Runs already made are copied (blade-thin's and blade-thin-4g0's).
    ("rolling-viscous-blade-thin", 3, {"contact.rolling.law": "viscous", "contact.rolling.viscous_coefficient": 2e-4,
                                       "blade.thickness": 5e-5},
     BOTH_ENDS_THREE_SEEDS),
    ("blade-thin-seeds", 3, {"blade.thickness": 5e-5}, BOTH_ENDS_THREE_SEEDS),
    # The same two sets for spring mu_R = 0.1, which took the one-seed lead at its 4 gamma_0 run (6.8)
    # and kept it once spring 0.2 was in (8.1): the spring's sets decide, the viscous ones are evidence.
    ("rolling-spring-seeds", 3, {"contact.rolling.law": "spring", "contact.rolling.friction": 0.1},
     BOTH_ENDS_THREE_SEEDS),
    ("rolling-spring-blade-thin", 3, {"contact.rolling.law": "spring", "contact.rolling.friction": 0.1, "blade.thickness": 5e-5},
     BOTH_ENDS_THREE_SEEDS),
    # The reservoir's depth (studies/meier2019/README.md): 21,000 particles hold 60 % of the automatic
    # dose; RESERVOIR_PARTICLES (42,000) hold 120 % at gamma 0. 63,000 checks that the layer no longer
    # moves with the depth once the dose is held; the 21,000 runs are kept as `reference-21000`.
    ("reservoir-depth", 3, {}, [("powder.particles", "42000,63000"), ("contact.surface_energy", gammas([0.0, GAMMA0, 4 * GAMMA0]))]),
    ("reference-21000", 3, {"powder.particles": 21000}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")]),
    # The reference as it ran without rolling resistance and with a 0.2 mm blade (the defaults
    # until 2026-12-22): the baseline of the rolling choice (report.py, rolling_choice) and of the
    # sweeps kept from then.
    ("reference-none", 3, {}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")]),
    ("reference-half-width-none", 3, {}, [("contact.surface_energy", gammas(GAMMAS)), ("powder.seed", "1,2,3")]),
    ("settle-speed-4g0", 3, {"contact.surface_energy": 4 * GAMMA0}, [("process.settle_speed", "0.001,0.0005")]),
    # Why 10 V0 carries the 4 gamma_0 layer off in patches at today's defaults (t/t0 0.31 and 0.27 on
    # seeds 1-2) where the former ones kept 0.50: the two changes between them taken apart, the
    # rolling law and the blade's thickness (spring + 50 um is blade-speed-10x's own seed 1, copied).
    ("blade-speed-10x-4g0-why", 3, {"blade.speed": 0.1, "contact.surface_energy": 4 * GAMMA0, "contact.friction": 0.4},
     [("contact.rolling.law", "none,spring"), ("blade.thickness", "5e-05,0.0002")]),
    # Why halving the substrate's adhesion leaves no layer at 4 gamma_0 at today's defaults (t/t0 0.040,
    # 95 % bare) where the former ones kept 0.718: gamma_W = gamma/2, mu_W = mu without rolling
    # resistance. The blade is today's 50 um (at 10 V0 its thickness moved nothing, and with
    # gamma_B = 0 it holds no particle), so the rolling law is the one change taken back.
    ("substrate-4g0-why", 3, {"blade.surface_energy": 0.0, "contact.surface_energy": 4 * GAMMA0,
                              "substrate.surface_energy": 2 * GAMMA0, "substrate.friction": 0.4},
     [("contact.rolling.law", "none")]),
    # The dose, the last suspect for the thin 4 gamma_0 layer: the paper gives only "a defined amount";
    # ours is 1.5 layer volumes. 2.5 takes a deeper reservoir to hold it (63,000 at full width).
    ("dose-2.5-layers", 3, {"process.dose_layers": 2.5, "powder.particles": 63000},
     [("contact.surface_energy", gammas(GAMMAS[2:]))]),
    # The blade's thickness, which the paper does not give (ours 0.2 mm): with gamma_B = 0 the 4 gamma_0
    # layer rises from t/t0 0.64 to 0.80, where the paper saw "slightly", so blade adhesion takes far
    # more out of our layer than out of the paper's; a particle held to the blade's underside is
    # dragged along it for the blade's thickness. A 50 um blade at every gamma, two more seeds at
    # 4 gamma_0, and one without blade adhesion (whose layer the thickness should then not move).
    ("blade-thin", 3, {"blade.thickness": 5e-5}, [("contact.surface_energy", gammas(GAMMAS))]),
    ("blade-thin-4g0", 3, {"blade.thickness": 5e-5, "contact.surface_energy": 4 * GAMMA0}, [("powder.seed", "2,3")]),
    ("blade-thin-no-adhesion-4g0", 3, {"blade.thickness": 5e-5, "contact.surface_energy": 4 * GAMMA0, "blade.surface_energy": 0.0},
     [("powder.seed", "1")]),
    # Sleeping (issue 16, lever 5; the recoating default since 2026-12-21, off in the study's base): the reference's seeds with it on, each run against its
    # twin in `reference` (same seed, 1 thread each beside one other study job): its cost in error
    # against the seed spread, and its gain in wall time (report.py: results/sleep.md).
    ("sleep-on", 3, {"numerics.sleep.enabled": True},
     [("contact.surface_energy", gammas(GAMMAS[2:])), ("powder.seed", "1,2,3")]),
]


# Every recoating sweep starts from the paper's reference with a reservoir that holds the dose: the
# paper's 21,000 particles hold 60 % of it, and the blade then sweeps the whole reservoir
# (README.md, "The reservoir's depth"). The example has 42,000 too since 2026-12-18; set here all the
# same, so that the study's specs do not follow the example's count. A sweep's own changes come after.
RESERVOIR_PARTICLES = 42000
# Sleeping stays off, as the study began (the recoating default since 2026-12-21 is on): its runs
# stay comparable with each other and with the runs kept from before. `sleep-on` measures what
# the default's sleeping changes (results/sleep.md: no bias beyond 0.79 of the seed spread at the 20 um cell).
# The rolling law and the blade's thickness are the defaults' since 2026-12-22 (spring, mu_R = 0.1,
# and 50 um: report.py, rolling_choice), named here so that a spec says what it ran with whatever
# the defaults of the day.
BASE_CHANGES = {"powder.particles": RESERVOIR_PARTICLES, "numerics.sleep.enabled": False,
                "contact.rolling.law": "spring", "contact.rolling.friction": 0.1, "blade.thickness": 5e-5}
# The base until 2026-12-22, without rolling resistance and with a 0.2 mm blade, of the sweeps kept
# from then as evidence: the rolling choice itself, sleeping's cost and the reservoir's depth.
NO_ROLLING_BASE = {"powder.particles": RESERVOIR_PARTICLES, "numerics.sleep.enabled": False, "contact.rolling.law": "none",
                   "blade.thickness": 2e-4}
NO_ROLLING = {"rolling-viscous", "rolling-spring", "rolling-viscous-seeds", "rolling-viscous-blade-thin", "blade-thin-seeds",
              "rolling-spring-seeds", "rolling-spring-blade-thin", "blade-thin", "blade-thin-4g0", "blade-thin-no-adhesion-4g0",
              "sleep-on", "reservoir-depth", "reference-21000", "reference-none", "reference-half-width-none"}
# Sweeps that are reported but never submitted: runs kept from before a base change. The rolling
# sweeps joined on 2026-12-24: the choice they served is made (results/rolling.md, by the rule
# written before it), and their 13 missing runs (the viscous three-seed sets, spring at gamma_0)
# are at the former base, so they could neither change it nor enter a table at today's.
ARCHIVED = {"reference-21000", "reference-none", "reference-half-width-none",
            "rolling-viscous", "rolling-spring", "rolling-viscous-seeds", "rolling-viscous-blade-thin"}

# The sweeps run at HALF_WIDTH (with half the particles of the full-width sweep, the same depth).
AT_HALF_WIDTH = {name for name, tier, *_ in SWEEPS if tier == 2 and name != "bulk-packing"} | {
    "rolling-viscous", "rolling-spring", "rolling-viscous-seeds", "rolling-viscous-blade-thin", "blade-thin-seeds",
    "rolling-spring-seeds", "rolling-spring-blade-thin", "dose-2.5-layers", "blade-thin", "blade-thin-4g0", "blade-thin-no-adhesion-4g0",
    "reference-half-width-none", "blade-speed-10x-4g0-why", "substrate-4g0-why"}

# The sweeps whose runs count as more seeds of another sweep's (the key's) in every table and figure.
SEEDS_OF = {"blade-speed-10x": ("blade-speed-10x-4g0-seeds",), "blade-no-adhesion": ("blade-no-adhesion-4g0-seeds",)}
# The tier-3 sweeps measured against another sweep than the reference (report.py, sensitivity.md):
# (sweep, the fields its runs must match).
YARDSTICK = {"blade-speed-10x-4g0-why": ("blade-speed-10x", {"contact__friction": 0.4}),
             "substrate-4g0-why": ("substrate-4g0", {"substrate__surface_energy": 2 * GAMMA0, "substrate__friction": 0.4})}

# What can change a default goes first, since a new default re-runs the rest. The rolling law and
# the blade did on 2026-12-22, so the study re-runs: the half-width reference (the suspects'
# baseline, 6 of its runs copied from rolling-spring-blade-thin), the dose, Tier 1, Tier 2; then
# the evidence runs still missing from before the change. The settle criterion went behind Tier 2
# on 2026-12-25: one seed at one gamma can name a free parameter but not change a default
# (README, "What the dose and settle runs can change"), and Tier 2 is what the paper's
# statements wait for. Within Tier 2 the shorter sweeps go first (blade-speed-10x before the
# 28,000-particle layer-thickness-4dmax), so that fewer runs are cut off at a session's end.
# blade-speed-10x-4g0-why went ahead of the rest of Tier 2 on 2026-12-25: three runs at 10 V0
# (about half an hour of one worker) that test the guess for the largest Tier 2 miss.
# substrate-4g0-why goes right behind substrate-4g0 for the same reason (one run, about 50 min of
# one worker): it tests the guess for the two gamma_W = gamma/2 misses.
RUN_FIRST = ["reference-half-width", "dose-2.5-layers", "reference",
             "layer-thickness", "blade-speed-10x", "blade-speed-10x-4g0-seeds", "layer-thickness-4dmax",
             "blade-speed-10x-4g0-why", "blade-no-adhesion", "substrate-4g0", "substrate-4g0-why",
             "friction-1.5x", "restitution-1.5x", "stiffness-4x", "stiffness-4x-4g0",
             "substrate-g0", "substrate-0.25g0", "substrate-0", "blade-no-adhesion-4g0-seeds", "bulk-packing",
             "settle-speed-4g0",
             "reservoir-depth", "rolling-spring-blade-thin", "rolling-viscous-seeds", "rolling-viscous-blade-thin",
             "rolling-viscous", "rolling-spring", "sleep-on", "blade-thin", "blade-thin-4g0", "blade-thin-no-adhesion-4g0",
             "blade-thin-seeds", "rolling-spring-seeds"]


def flatten(j, prefix, out):
    """The CSV columns of a metrics document, as recoat-client sweep names them."""
    if isinstance(j, dict):
        for k, v in j.items():
            path = f"{prefix}.{k}" if prefix else k
            if isinstance(v, list) and k in ("lost_particles", "stages"):
                out[path + ".count"] = str(len(v))
            else:
                flatten(v, path, out)
    elif isinstance(j, list):
        for i, v in enumerate(j):
            flatten(v, f"{prefix}.{i}" if prefix else str(i), out)
    elif isinstance(j, bool):
        out[prefix] = "true" if j else "false"
    elif isinstance(j, (int, float)):
        out[prefix] = repr(j)


def csv_cell(s):
    s = str(s)
    return s if not any(c in s for c in ',"\n') else '"' + s.replace('"', '""') + '"'


def saved_runs(runs_dir):
    """(spec SHA-256, spec, metrics, job record) of every finished run in runs_dir, in SHA order."""
    for sha in sorted(os.listdir(runs_dir)) if os.path.isdir(runs_dir) else []:
        folder = os.path.join(runs_dir, sha)
        if not os.path.exists(os.path.join(folder, "metrics.json")):
            continue  # still being saved
        job_path = os.path.join(folder, "job.json")
        yield (sha, json.load(open(os.path.join(folder, "spec.json"))), json.load(open(os.path.join(folder, "metrics.json"))),
               json.load(open(job_path)) if os.path.exists(job_path) else {})


def seed_csv(path, vary, combination_hashes):
    """results/SWEEP.csv from this sweep's runs already kept in results/runs/ (recoat-client keeps
    those rows with --resume), so that a sweep's table never lists another sweep's runs."""
    rows = []
    for sha, spec, metrics, job in saved_runs(RUNS):
        if sha not in combination_hashes:
            continue
        row = {"job": job["id"], "state": "succeeded", "spec_sha256": sha}
        for field, _ in vary:
            node = spec
            for k in field.split("."):
                node = node.get(k, {}) if isinstance(node, dict) else {}
            row[field] = json.dumps(node) if node != {} else ""
        flatten(metrics, "", row)
        rows.append(row)
    columns = ["job"] + [f for f, _ in vary] + ["state", "spec_sha256"]
    extra = sorted({k for r in rows for k in r} - set(columns))
    with open(path, "w") as f:
        f.write(",".join(csv_cell(c) for c in columns + extra + ["error"]) + "\n")
        for r in rows:
            f.write(",".join(csv_cell(r.get(c, "")) for c in columns + extra + [""]) + "\n")


class Server:
    def __init__(self, url):
        self.url = url.rstrip("/")

    def get(self, path, raw=False):
        with urllib.request.urlopen(self.url + path, timeout=60) as r:
            data = r.read()
        return data if raw else json.loads(data)


def save_run(server, job):
    """results/runs/SHA/: what a succeeded job leaves for the study, written as it lands."""
    folder = os.path.join(RUNS, job["spec_hash"])
    if os.path.exists(os.path.join(folder, "metrics.json")):
        return False
    os.makedirs(folder, exist_ok=True)
    particles = server.get(f"/v1/jobs/{job['id']}/files/particles.csv", raw=True).decode().splitlines()
    header = particles[0].split(",")
    cols = [header.index(c) for c in ("id", "x", "y", "z", "r")]
    with gzip.open(os.path.join(folder, "particles.csv.gz"), "wt") as out:
        out.write("id,x,y,z,r\n")
        for line in particles[1:]:
            v = line.split(",")
            out.write(",".join(v[c] for c in cols) + "\n")
    record = server.get(f"/v1/jobs/{job['id']}")
    with open(os.path.join(folder, "job.json"), "w") as f:
        json.dump({k: record.get(k) for k in ("id", "name", "created", "started", "finished", "wall_time", "attempts",
                                               "slurm_job_id", "summary", "spec_hash")}, f, indent=2)
    with open(os.path.join(folder, "spec.json"), "wb") as f:
        f.write(server.get(f"/v1/jobs/{job['id']}/spec", raw=True))
    metrics = server.get(f"/v1/jobs/{job['id']}/metrics")
    with open(os.path.join(folder, "metrics.json.part"), "w") as f:
        json.dump(metrics, f, indent=2)
    os.rename(os.path.join(folder, "metrics.json.part"), os.path.join(folder, "metrics.json"))  # last: marks it done
    return True


def collect(server, stop):
    """Saves every succeeded job of the server as it lands, until `stop` is set (then once more)."""
    while True:
        last = stop.is_set()
        token = ""
        while True:
            try:
                page = server.get("/v1/jobs?state=succeeded&limit=200" + (f"&page_token={token}" if token else ""))
            except Exception as e:  # a busy or restarting server: the next pass lists again
                print(f"study: could not list the succeeded jobs yet: {e}", flush=True)
                break
            for job in page["jobs"]:
                try:
                    if save_run(server, job):
                        print(f"study: saved {job['name']} -> results/runs/{job['spec_hash'][:12]}...", flush=True)
                except Exception as e:  # a job deleted meanwhile, a server restart: the next pass retries
                    print(f"study: could not save job {job['id']} yet: {e}", flush=True)
            token = page.get("next_page_token") or ""
            if not token:
                break
        if last:
            return
        stop.wait(15)


def sweep_base(entry, base_file=REFERENCE, deep_bed=DEEP_BED):
    """The spec a sweep varies: its base file (the reference, or the deep bed for bulk-packing) with
    BASE_CHANGES, or NO_ROLLING_BASE for the sweeps kept from before the rolling default (for the
    reference only: a --base of one's own, e.g. the tests' tiny spec, is taken as it is), then the sweep's changes, at HALF_WIDTH for the sweeps AT_HALF_WIDTH, named meier2019-NAME."""
    name, tier, changes, vary, *base_path = entry
    packing = base_path == [DEEP_BED]
    base = json.load(open(deep_bed if packing else base_path[0] if base_path else base_file))
    base["name"] = f"meier2019-{name}"
    base.pop("description", None)
    own_base = packing or os.path.abspath(base_file) != os.path.abspath(REFERENCE)
    changes = changes if own_base else {**(NO_ROLLING_BASE if name in NO_ROLLING else BASE_CHANGES), **changes}
    if name in AT_HALF_WIDTH and not own_base:
        changes = {**changes, "bed.width": HALF_WIDTH, "powder.particles": changes["powder.particles"] // 2}
    for path, value in changes.items():
        set_path(base, path, value)
    return base


def current_runs(base_file=REFERENCE, deep_bed=DEEP_BED):
    """Spec SHA-256 -> sweep name, for every combination of every sweep as the study stands."""
    out = {}
    for entry in SWEEPS:
        for spec in combinations(sweep_base(entry, base_file, deep_bed), entry[3]):
            out[spec_hash(spec)] = entry[0]
    return out


def planned_particle_steps(recoat, spec):
    """The engine's bound of a spec's work (`recoat validate`: "at most N steps = X particle-steps")."""
    with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
        json.dump(spec, f)
        f.flush()
        out = subprocess.run([recoat, "validate", f.name], capture_output=True, text=True).stdout
    words = out.replace(",", " ").split()
    return float(words[words.index("particle-steps") - 1]) if "particle-steps" in words else None


def time_left(sweeps, recoat, base_file=REFERENCE, deep_bed=DEEP_BED):
    """How much of the study is left, in runs and in worker-hours: each missing run's planned work
    (`recoat validate`, a bound) at the median wall time per planned particle-step of the recoating
    runs kept so far at its surface energy (the bound is looser where adhesion is strong), or of all
    of them (1 thread each, beside another study job). A run whose physics another sweep holds is
    not counted: `sync` copies it. Runs in progress count whole."""
    if not os.path.exists(recoat):
        return f"study: time left not estimated ({recoat} is not built)"
    have = {}
    for _, spec, metrics, _ in saved_runs(RUNS):
        have[physics(spec)] = (spec, metrics.get("run", {}).get("wall_time"))
    missing = {}
    for entry in sweeps:
        if entry[0] in ARCHIVED:
            continue
        for spec in combinations(sweep_base(entry, base_file, deep_bed), entry[3]):
            key = physics(spec)
            if key not in have:
                missing[key] = spec
    gamma = lambda spec: spec.get("contact", {}).get("surface_energy", GAMMA0)  # noqa: E731 (the spec default)
    rates = {}
    for spec, wall in have.values():
        if wall and spec.get("kind") == "recoating" and (planned := planned_particle_steps(recoat, spec)):
            rates.setdefault(gamma(spec), []).append(wall / planned)
    every = sorted(r for values in rates.values() for r in values)
    if not missing or not every:
        return f"study: {len(missing)} runs left"
    median = lambda values: sorted(values)[len(values) // 2]  # noqa: E731
    seconds = sum((planned_particle_steps(recoat, spec) or 0) * median(rates.get(gamma(spec), every))
                  for spec in missing.values())
    span = lambda t: f"{t / 3600:.0f} h" if t >= 36000 else f"{t / 3600:.1f} h" if t >= 3600 else f"{t / 60:.1f} min"  # noqa: E731
    return (f"study: {len(missing)} runs left, about {span(seconds)} of one worker ({span(seconds / 2)} on 2 workers) "
            f"at the wall time per planned particle-step of the {len(every)} recoating runs so far")


# The particle-particle interaction fields with a plain default (a number, not null or derived), as
# the spec schema states them: what a wall field not given copies.
CONTACT_DEFAULTS = {f: p["default"] for f, p in json.load(open(os.path.join(ROOT, "schemas", "recoating-spec.schema.json")))
                    ["properties"]["contact"]["properties"].items() if isinstance(p.get("default"), (int, float))}


def canonical(spec):
    """The spec's text as recoat-client hashes it (nlohmann's dump(): sorted keys, no spaces)."""
    return json.dumps(spec, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def physics(spec):
    """A spec's physics, as canonical text: without its name, and without the blade's and the
    substrate's interaction fields that repeat the value they would copy anyway (interaction
    fields not given copy the particle-particle value, the spec schema says). So a spec that names
    gamma_B = gamma is the run that inherits it: `blade-no-adhesion` at gamma 0 is the reference's
    run at gamma 0 (2026-12-24: run again, it matched to the last digit)."""
    s = json.loads(json.dumps({k: v for k, v in spec.items() if k != "name"}))
    contact = s.get("contact", {})
    for section in ("substrate", "blade"):
        wall = s.get(section)
        if not isinstance(wall, dict):
            continue
        for field in [f for f in wall if f in CONTACT_DEFAULTS]:
            if wall[field] == contact.get(field, CONTACT_DEFAULTS[field]):
                del wall[field]
        if not wall:
            del s[section]
    return canonical(s)


def spec_hash(spec):
    """The spec's SHA-256 as recoat-client and the server key it (of its canonical text)."""
    return hashlib.sha256(canonical(spec).encode()).hexdigest()


def combinations(base, vary):
    """Every spec of a sweep, as recoat-client builds them (first --vary slowest)."""
    specs = [base]
    for field, values in vary:
        nxt = []
        for spec in specs:
            for text in values.split(","):
                try:
                    value = json.loads(text)
                except ValueError:
                    value = text
                s = json.loads(json.dumps(spec))
                set_path(s, field, value)
                nxt.append(s)
        specs = nxt
    return specs


def reuse_runs(base, vary):
    """A combination whose physics some other sweep has already run (the same spec but for its
    name and for wall fields that repeat what they copy, `physics`; e.g. the reference case at a
    depth the reservoir-depth sweep ran first) is copied in
    under this sweep's name instead of being run again. Returns how many were copied."""
    by_physics = {}
    for sha, spec, _, _ in saved_runs(RUNS):
        by_physics.setdefault(physics(spec), sha)
    copied = 0
    for spec in combinations(base, vary):
        text = canonical(spec)
        sha = spec_hash(spec)
        source = by_physics.get(physics(spec))
        if source is None or source == sha or os.path.exists(os.path.join(RUNS, sha, "metrics.json")):
            continue
        folder, tmp = os.path.join(RUNS, sha), os.path.join(RUNS, sha + ".part")
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(os.path.join(RUNS, source), tmp)
        with open(os.path.join(tmp, "spec.json"), "w") as f:
            f.write(text)
        job_path = os.path.join(tmp, "job.json")
        job = json.load(open(job_path)) if os.path.exists(job_path) else {}
        job.update({"name": spec.get("name"), "spec_hash": sha, "copied_from": source})
        json.dump(job, open(job_path, "w"), indent=2)
        shutil.rmtree(folder, ignore_errors=True)
        os.rename(tmp, folder)
        print(f"study: {spec.get('name')}: the run {source[:12]}... has this physics; copied as {sha[:12]}...", flush=True)
        copied += 1
    return copied


def submitted(log_path, client, start, timeout=120):
    """Waits until a sweep client has submitted its jobs (its first progress line after byte
    `start` of its log: the log is appended to, and an earlier run's lines must not count) or ended."""
    deadline = time.time() + timeout
    while time.time() < deadline and client.poll() is None:
        with open(log_path) as f:
            f.seek(start)
            if "sweep: " in f.read():
                return
        time.sleep(0.5)


def main():
    global RESULTS, RUNS
    # A plain `kill` (as a session's end sends) stops the server and the clients too, through the
    # `finally` below, instead of leaving them running on the data folder.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["run", "list", "sync"])
    ap.add_argument("--server", default="")
    ap.add_argument("--only", default="")
    ap.add_argument("--tier", default="all", choices=["1", "2", "3", "all"])
    ap.add_argument("--first", default="",
                    help="sweeps (comma-separated) to queue ahead of RUN_FIRST's order this time, e.g. short runs "
                         "for a session's last hour: a run cut off by a new machine starts over")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--base", default=REFERENCE, help="the spec every recoating sweep changes (default: the paper's reference)")
    ap.add_argument("--deep-bed", default=DEEP_BED, help="the packing spec of the bulk-packing sweep (default: examples/deep-bed.json)")
    ap.add_argument("--results", default=os.path.join(HERE, "results"))
    ap.add_argument("--data", default=os.path.join(HERE, ".data"), help="the local server's data folder")
    ap.add_argument("--workers", type=int, default=1,
                    help="the local server's jobs at once (each gets cores / workers threads; 2 on 2 cores is ~10 %% more runs per hour)")
    a = ap.parse_args()
    RESULTS, RUNS = a.results, os.path.join(a.results, "runs")
    sweeps = [s for s in SWEEPS if (a.tier == "all" or str(s[1]) == a.tier) and (not a.only or s[0] in a.only.split(","))]
    # Run order: the sweeps behind the paper's most specific statements first (the whole study is
    # many sessions long); SWEEPS keeps the paper's order for the tables.
    first = [n for n in a.first.split(",") if n]
    unknown = [n for n in first if n not in {s[0] for s in SWEEPS}]
    if unknown:
        sys.exit(f"study: --first names no sweep: {', '.join(unknown)} (study.py list shows them)")
    order = first + [n for n in RUN_FIRST if n not in first]
    sweeps.sort(key=lambda s: order.index(s[0]) if s[0] in order else len(order))
    os.makedirs(RUNS, exist_ok=True)
    if a.command == "sync":  # what `run` does first, without a server: copy runs across sweeps
        for entry in sweeps:
            reuse_runs(sweep_base(entry, a.base, a.deep_bed), entry[3])
        return
    if a.command == "list":
        done = {}
        current = current_runs(a.base, a.deep_bed)  # runs from before a base change do not count
        for sha, spec, _, _ in saved_runs(RUNS):
            if current.get(sha) == spec.get("name", "").removeprefix("meier2019-"):
                done[spec.get("name", "")] = done.get(spec.get("name", ""), 0) + 1
        for name, tier, changes, vary, *_ in sweeps:
            n = 1
            for _, values in vary:
                n *= len(values.split(","))
            print(f"tier {tier}  {name:22s} {done.get('meier2019-' + name, 0):3d} of {n:3d} runs done  {'half width  ' if name in AT_HALF_WIDTH else ''}changes {changes}  "
                  f"vary {[f for f, _ in vary]}")
        print(time_left(sweeps, os.path.join(a.build, "runner", "recoat"), a.base, a.deep_bed))
        return
    proc = None
    url = a.server
    if not url:
        data = a.data
        os.makedirs(data, exist_ok=True)
        port_file = os.path.join(data, "port")
        if os.path.exists(port_file):
            os.remove(port_file)
        proc = subprocess.Popen([os.path.join(a.build, "server", "recoat-server"), "--port", "0", "--port-file", port_file,
                                 "--data", data, "--workers", str(a.workers), "--max-particle-steps", "1e12",
                                 # Every run of this script restarts the server, cutting short the
                                 # jobs it was running; they resume, and must not fail for it. They
                                 # continue from a checkpoint (DATA/jobs/ID.checkpoint) kept every
                                 # 5 minutes and when the server stops: a session's end costs at most that.
                                 "--max-attempts", "100", "--max-queue", "100000", "--checkpoint-seconds", "300"],
                                stdout=open(os.path.join(data, "server.log"), "a"), stderr=subprocess.STDOUT)
        for _ in range(200):
            if os.path.exists(port_file) or proc.poll() is not None:
                break
            time.sleep(0.05)
        if not os.path.exists(port_file):
            proc.kill()
            sys.exit(f"study: the local recoat-server did not start; see {os.path.join(data, 'server.log')}")
        url = f"http://127.0.0.1:{int(open(port_file).read())}"
    server = Server(url)
    stop = threading.Event()
    collector = threading.Thread(target=collect, args=(server, stop), daemon=True)
    collector.start()
    rc = 0
    clients = []
    logs = os.path.join(a.data, "sweeps")
    os.makedirs(logs, exist_ok=True)
    try:
        for entry in sweeps:
            name, tier, changes, vary, *_ = entry
            base = sweep_base(entry, a.base, a.deep_bed)
            spec_path = os.path.join(RESULTS, f"{name}.spec.json")
            with open(spec_path, "w") as f:
                json.dump(base, f, indent=2)
            table = os.path.join(RESULTS, f"{name}.csv")
            reuse_runs(base, vary)
            seed_csv(table, vary, {spec_hash(c) for c in combinations(base, vary)})
            if name in ARCHIVED:
                continue
            args = [os.path.join(a.build, "client", "recoat-client"), "--server", url, "sweep", spec_path]
            for field, values in vary:
                args += ["--vary", f"{field}={values}"]
            # Every sweep at once, so that no worker idles at the end of one sweep while the next
            # waits; each is started after the previous one has submitted its jobs (the queue
            # runs them in RUN_FIRST order). Each client's progress goes to DATA/sweeps/NAME.log.
            log_path = os.path.join(logs, f"{name}.log")
            print(f"study: sweep {name} (progress: {log_path})", flush=True)
            log = open(log_path, "a")
            start = log.tell()
            clients.append((name, subprocess.Popen(args + ["-o", table, "--resume"], stdout=log, stderr=subprocess.STDOUT), log_path))
            submitted(log_path, clients[-1][1], start)
        for name, client, log_path in clients:
            code = client.wait()
            print(f"study: sweep {name} ended ({'all done' if code == 0 else f'exit {code}, see {log_path}'})", flush=True)
            rc = rc or code
    finally:
        for _, client, _ in clients:
            if client.poll() is None:
                client.terminate()
        stop.set()
        collector.join()
        if proc:
            proc.terminate()
            proc.wait(60)
    sys.exit(rc)


if __name__ == "__main__":
    main()
