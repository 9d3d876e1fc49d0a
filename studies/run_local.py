#!/usr/bin/env python3
"""Runs a list of spec variations with the local runner, one folder each, and skips any run whose
folder already holds its metrics: re-running the same command resumes where the last one stopped.

    python3 studies/run_local.py RESULTS_DIR --recoat build/runner/recoat [--threads 1] \
        NAME=BASE.json[,path=value,...] ...

e.g.  g4-f0.3-s2=examples/surface-energy-4x.json,powder.seed=2,numerics.time_step_factor=0.3

Each finished run keeps (a few hundred kB in all): metrics.json, particles.csv.gz (the final
particles as id,x,y,z,r, so that a metric definition can be re-applied with `recoat analyze`
without simulating again), spec.json
(the exact spec run) and run.json (wall time, threads, git commit, host). result.h5 is dropped.
Values are parsed as JSON where they parse, else kept as strings. A factor above 0.2 also sets
numerics.allow_unsafe_time_step, which the engine asks for there.
"""
import argparse
import gzip
import json
import os
import shutil
import socket
import subprocess
import sys
import time


def set_path(doc, path, value):
    node = doc
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value


def get_path(doc, path, default=None):
    """The value at a dotted spec path, or default where the spec does not name it."""
    node = doc
    for k in path.split("."):
        if not isinstance(node, dict) or k not in node:
            return default
        node = node[k]
    return node


def parse_run(text):
    name, _, rest = text.partition("=")
    parts = rest.split(",")
    base, changes = parts[0], {}
    for p in parts[1:]:
        k, _, v = p.partition("=")
        try:
            changes[k] = json.loads(v)
        except json.JSONDecodeError:
            changes[k] = v
    if not name or not base or not all(changes):
        sys.exit(f"run_local: '{text}' is not NAME=BASE.json[,path=value,...]")
    return name, base, changes


def git_commit(given):
    if given:
        return given
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except OSError:
        return ""


def compact_particles(src, dst):
    """The final particles as id,x,y,z,r (what `recoat analyze` reads), gzipped; velocities dropped."""
    with open(src) as f, gzip.open(dst, "wt") as out:
        header = f.readline().strip().split(",")
        cols = [header.index(c) for c in ("id", "x", "y", "z", "r")]
        out.write("id,x,y,z,r\n")
        for line in f:
            v = line.rstrip("\n").split(",")
            out.write(",".join(v[c] for c in cols) + "\n")


def run_one(results, recoat, threads, commit, name, base, changes):
    folder = os.path.join(results, name)
    if os.path.exists(os.path.join(folder, "metrics.json")):
        print(f"{name}: done already, skipped", flush=True)
        return True
    spec = json.load(open(base))
    for k, v in changes.items():
        set_path(spec, k, v)
    factor = spec.get("numerics", {}).get("time_step_factor")
    if factor is not None and factor > 0.2:
        set_path(spec, "numerics.allow_unsafe_time_step", True)
    spec["name"] = name
    work = folder + ".partial"
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    spec_path = os.path.join(work, "spec.json")
    with open(spec_path, "w") as f:
        json.dump(spec, f, indent=2)
    out = os.path.join(work, "out")
    t0 = time.time()
    with open(os.path.join(work, "log.txt"), "w") as log:
        rc = subprocess.run([recoat, "run", spec_path, "-o", out, "--threads", str(threads)],
                            stdout=log, stderr=subprocess.STDOUT).returncode
    wall = time.time() - t0
    if rc != 0:
        print(f"{name}: failed with exit code {rc} (see {work}/log.txt)", flush=True)
        return False
    metrics = json.load(open(os.path.join(out, "metrics.json")))
    compact_particles(os.path.join(out, "particles.csv"), os.path.join(work, "particles.csv.gz"))
    with open(os.path.join(work, "run.json"), "w") as f:
        json.dump({"base": base, "changes": changes, "threads": threads, "wall_time": wall,
                   "commit": git_commit(commit), "host": socket.gethostname(),
                   "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}, f, indent=2)
    shutil.rmtree(out)
    os.remove(os.path.join(work, "log.txt"))
    with open(os.path.join(work, "metrics.json"), "w") as f:  # last: its presence marks the run done
        json.dump(metrics, f, indent=2)
    shutil.rmtree(folder, ignore_errors=True)
    os.rename(work, folder)
    print(f"{name}: done in {wall:.0f} s", flush=True)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results")
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--recoat", required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--commit", default="", help="the commit the recoat binary was built from (default: this checkout's HEAD)")
    a = ap.parse_args()
    os.makedirs(a.results, exist_ok=True)
    runs = [parse_run(r) for r in a.runs]
    failed = [name for name, base, changes in runs if not run_one(a.results, a.recoat, a.threads, a.commit, name, base, changes)]
    if failed:
        sys.exit(f"run_local: {len(failed)} run(s) failed: {', '.join(failed)}")


if __name__ == "__main__":
    main()
