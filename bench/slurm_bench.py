#!/usr/bin/env python3
"""The Slurm executor against the local one (issue 14), on a one-node Slurm cluster on localhost
(tests/server/slurm_cluster.py; as root, with Debian's slurm-wlm and munge).

    python3 bench/slurm_bench.py build OUT.json [--jobs 8] [--latency-jobs 10] [--spec examples/quick.json]

1. Submit-to-start latency: tiny jobs one at a time on the idle cluster; from the POST to the
   job's `started` (the server's poll sees RUNNING; poll interval 0.2 s) and Slurm's own
   SubmitTime -> StartTime (whole seconds).
2. Throughput: `recoat-client sweep` of --jobs copies of the spec (powder.seed 1..N), once through
   a local server (--workers = CPUs, --job-threads 1) and once through the Slurm executor
   (--slurm-cpus-per-task 1 on a node of the machine's CPUs): wall time of each sweep.
"""
import argparse
import calendar
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "server"))
from service import Server  # noqa: E402
from slurm_cluster import SlurmCluster  # noqa: E402


def sweep(client, server, spec, jobs):
    table = os.path.join(server.data, "sweep.csv")
    t0 = time.time()
    r = subprocess.run([client, "--server", server.url, "sweep", spec, "--vary",
                        "powder.seed=" + ",".join(str(i) for i in range(1, jobs + 1)), "-o", table],
                       capture_output=True, text=True)
    wall = time.time() - t0
    if r.returncode != 0:
        sys.exit(f"sweep failed: {r.stderr[-2000:]}")
    rows = open(table).read().splitlines()
    return wall, len(rows) - 1


def iso_seconds(text):
    """Seconds since the epoch of an ISO 8601 time: the server's (UTC, ms) or Slurm's (this host's zone, whole s)."""
    t = time.strptime(text[:19], "%Y-%m-%dT%H:%M:%S")
    base = calendar.timegm(t) if text.endswith("Z") else time.mktime(t)
    return base + (float("0." + text[20:23]) if len(text) > 23 else 0.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("out")
    ap.add_argument("--jobs", type=int, default=8)
    ap.add_argument("--latency-jobs", type=int, default=10)
    ap.add_argument("--spec", default=os.path.join(ROOT, "examples", "quick.json"))
    a = ap.parse_args()
    server_bin = os.path.join(a.build, "server", "recoat-server")
    client_bin = os.path.join(a.build, "client", "recoat-client")
    cpus = os.cpu_count()
    tiny = json.load(open(os.path.join(ROOT, "tests", "server", "tiny.json")))
    result = {"cpus": cpus, "jobs": a.jobs, "spec": os.path.relpath(a.spec, ROOT)}

    with SlurmCluster(cpus=cpus) as cluster:
        os.environ["SLURM_CONF"] = cluster.conf
        s = Server(server_bin, args=["--executor", "slurm", "--slurm-poll-seconds", "0.2", "--slurm-cpus-per-task", "1"])
        try:
            server_latency, slurm_latency = [], []
            for i in range(a.latency_jobs):
                t0 = time.time()
                status, _, job = s.json("POST", "/v1/jobs", dict(tiny, name=f"latency-{i}"))
                assert status == 201, job
                j = s.wait(job["id"], until=("running", "succeeded"), predicate=lambda j: bool(j["started"]))
                server_latency.append(iso_seconds(j["started"]) - t0)
                s.wait(job["id"])
                fields = dict(f.split("=", 1) for f in cluster.scontrol("show", "job", "-o", j["slurm_job_id"]).split()
                              if "=" in f)
                slurm_latency.append(iso_seconds(fields["StartTime"]) - iso_seconds(fields["SubmitTime"]))
            result["submit_to_start_seconds"] = {
                "server": sorted(round(x, 2) for x in server_latency),
                "slurm_submit_to_start": sorted(slurm_latency),
            }
            print("submit to start:", result["submit_to_start_seconds"], flush=True)
            wall, rows = sweep(client_bin, s, a.spec, a.jobs)
            result["slurm_sweep_seconds"] = round(wall, 1)
            print(f"slurm sweep: {rows} jobs in {wall:.1f} s", flush=True)
        finally:
            s.stop()

    s = Server(server_bin, args=["--workers", str(cpus), "--job-threads", "1"])
    try:
        wall, rows = sweep(client_bin, s, a.spec, a.jobs)
        result["local_sweep_seconds"] = round(wall, 1)
        print(f"local sweep: {rows} jobs in {wall:.1f} s", flush=True)
    finally:
        s.stop()
    result["date"] = time.strftime("%Y-%m-%d")
    with open(a.out, "w") as f:
        json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
