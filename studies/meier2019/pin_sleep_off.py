#!/usr/bin/env python3
"""Re-keys the study's kept recoating runs after sleeping became the recoating default (2026-12-21).

    python3 studies/meier2019/pin_sleep_off.py [--results DIR] [--dry-run]

A run kept before then ran with sleeping off (the default then) and its spec does not name it. The
study now pins `numerics.sleep.enabled: false` in its base (study.py, BASE_CHANGES), so each such
run's spec gains that field, which is what it ran with, and its folder moves to the new spec's
SHA-256 (job.json keeps the old one as `submitted_spec_hash`). Packing runs are left alone (their
default stays off), and so are specs that name sleeping already. Running it again changes nothing.
Stop the study's server first, and start the next one on a new data folder: a server that still
holds the old jobs would save them again under their old hashes (study.py, collect()).
"""
import argparse
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from study import canonical, spec_hash  # noqa: E402  (the study's one hash of a spec)


def pinned(spec):
    """The spec with sleeping named as it ran (off), or None when it needs no change."""
    if spec.get("kind", "recoating") != "recoating" or "enabled" in spec.get("numerics", {}).get("sleep", {}):
        return None
    spec = json.loads(json.dumps(spec))
    spec.setdefault("numerics", {}).setdefault("sleep", {})["enabled"] = False
    return spec


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=os.path.join(HERE, "results"))
    ap.add_argument("--dry-run", action="store_true")
    a = ap.parse_args()
    runs = os.path.join(a.results, "runs")
    moved, renamed = 0, {}
    for sha in sorted(os.listdir(runs)):
        folder = os.path.join(runs, sha)
        # A run folder is named by its hash; SHA.part is a copy study.py had not finished.
        if not re.fullmatch(r"[0-9a-f]{64}", sha) or not os.path.exists(os.path.join(folder, "metrics.json")):
            continue
        spec = pinned(json.load(open(os.path.join(folder, "spec.json"))))
        if spec is None:
            continue
        new = spec_hash(spec)
        target = os.path.join(runs, new)
        print(f"{spec.get('name')}: {sha[:12]}... -> {new[:12]}...{' (exists: old folder removed)' if os.path.exists(target) else ''}")
        moved += 1
        if a.dry_run:
            continue
        if os.path.exists(target):  # the same physics kept twice: keep the one already re-keyed
            for name in os.listdir(folder):
                os.remove(os.path.join(folder, name))
            os.rmdir(folder)
            renamed[sha] = new
            continue
        with open(os.path.join(folder, "spec.json"), "w", encoding="utf-8") as f:
            f.write(canonical(spec))
        job_path = os.path.join(folder, "job.json")
        job = json.load(open(job_path)) if os.path.exists(job_path) else {}
        job.setdefault("submitted_spec_hash", job.get("spec_hash", sha))
        job["spec_hash"] = new
        json.dump(job, open(job_path, "w"), indent=2)
        os.rename(folder, target)
        renamed[sha] = new
    for sha in os.listdir(runs):  # a run copied from a moved one names where its source is now
        job_path = os.path.join(runs, sha, "job.json")
        if os.path.exists(job_path) and (job := json.load(open(job_path))).get("copied_from") in renamed:
            job["copied_from"] = renamed[job["copied_from"]]
            json.dump(job, open(job_path, "w"), indent=2)
    print(f"pin_sleep_off: {moved} runs {'would move' if a.dry_run else 'moved'}")


if __name__ == "__main__":
    main()
