#!/usr/bin/env python3
"""Re-keys the study's kept recoating runs when a recoating default changes.

    python3 studies/meier2019/pin_defaults.py --set PATH=JSON [--set ...] [--kind KIND ...] [--results DIR] [--dry-run]
    python3 studies/meier2019/pin_defaults.py --set numerics.sleep.enabled=false   # 2026-12-21
    python3 studies/meier2019/pin_defaults.py --set 'contact.rolling.law="none"' --kind recoating --kind packing   # 2026-12-22

A kept run whose spec does not name a field ran with the default of its day. When that default
changes, the spec would mean other physics, and worse, a new run at the new default would have the
same spec and hash, so the study would take the old run for it. So each recoating run that does
not name PATH gets PATH = the old default (the JSON value given), which is what it ran with, and
its folder moves to the new spec's SHA-256 (job.json keeps the first one as `submitted_spec_hash`).
Only recoating runs are pinned unless --kind names the kinds whose default changed (the packing
kind shares the contact law's), and specs that name PATH already are left alone. Running it again changes
nothing. Stop the study's server first, and start the next one on a new data folder: a server that
still holds the old jobs would save them again under their old hashes (study.py, collect()).
First used when sleeping became the recoating default (`numerics.sleep.enabled=false`).
"""
import argparse
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from study import canonical, set_path, spec_hash  # noqa: E402  (the study's one hash and setter of a spec)
from run_local import get_path  # noqa: E402  (on the path once study is imported)


_ABSENT = object()


def named(spec, path):
    return get_path(spec, path, _ABSENT) is not _ABSENT


def pinned(spec, fields, kinds=("recoating",)):
    """The spec with each of fields (path, old default) it does not name written in, or None when it
    needs no change (or is of none of kinds)."""
    if spec.get("kind", "recoating") not in kinds:
        return None
    missing = [(path, value) for path, value in fields if not named(spec, path)]
    if not missing:
        return None
    spec = json.loads(json.dumps(spec))
    for path, value in missing:
        set_path(spec, path, value)
    return spec


def field(text):
    """PATH=JSON, e.g. numerics.sleep.enabled=false or contact.rolling.law=\"none\"."""
    path, sep, value = text.partition("=")
    if not sep or not path:
        raise argparse.ArgumentTypeError(f"--set wants PATH=JSON, got {text!r}")
    try:
        return path, json.loads(value)
    except json.JSONDecodeError:
        raise argparse.ArgumentTypeError(f"--set {path}: {value!r} is not JSON (a string needs its quotes)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", type=field, action="append", required=True, metavar="PATH=JSON",
                    help="a recoating default that changed, with the value the kept runs ran with")
    ap.add_argument("--kind", action="append", choices=["recoating", "packing"],
                    help="a spec kind whose default changed (repeatable; default: recoating)")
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
        spec = pinned(json.load(open(os.path.join(folder, "spec.json"))), a.set, a.kind or ["recoating"])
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
    print(f"pin_defaults: {moved} runs {'would move' if a.dry_run else 'moved'}")


if __name__ == "__main__":
    main()
