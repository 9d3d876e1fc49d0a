"""recoat-server's Slurm executor against a real one-node Slurm cluster on localhost (issue 14).

usage: test_slurm.py CASE SERVER CLIENT REPO_ROOT
CASE: same_as_local | sweep | cancel | restart | node_lost | failures | refused

Each case starts its own cluster (slurm_cluster.py: munged, slurmctld, slurmd from Debian's
slurm-wlm) and stops it by process id at the end. Skipped (exit 77) only where the cluster
cannot run at all: not root, or Slurm not installed (scripts/setup.sh installs it with
RECOAT_WITH_SLURM=1); with RECOAT_REQUIRE_SLURM=1 (scripts/test.sh's default) those fail instead.
"""
import csv
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from service import Server, with_changes  # noqa: E402
from slurm_cluster import SKIP, SlurmCluster, missing_programs  # noqa: E402

case, SERVER, CLIENT, ROOT = sys.argv[1:5]
TINY = json.load(open(os.path.join(ROOT, "tests", "server", "tiny.json")))
SLOW = with_changes(TINY, {"name": "slow", "blade.speed": 0.001})  # ~25 s on one core
# Fast enough to check, slow enough for a time limit of 1 min to cut it (~250 s on one core).
VERY_SLOW = with_changes(TINY, {"name": "very-slow", "blade.speed": 0.0001})


def slurm_server(cluster, *args, data=None):
    os.environ["SLURM_CONF"] = cluster.conf  # inherited by recoat-server and its sbatch calls
    return Server(SERVER, data=data, args=["--executor", "slurm", "--slurm-poll-seconds", "0.2", *args])


def submit(server, spec, expect=201):
    status, _, job = server.json("POST", "/v1/jobs", spec)
    assert status == expect, (status, job)
    return job


def metrics_without_times(doc):
    """The metrics less what the clock measured (each stage keeps its name and steps)."""
    doc = json.loads(json.dumps(doc))
    run = doc.get("run", {})
    run.pop("wall_time", None)
    run["stages"] = [{"stage": st["stage"], "steps": st["steps"]} for st in run.get("stages", [])]
    return doc


def files_left(server, job_id):
    jobs = os.path.join(server.data, "jobs")
    return [f for f in os.listdir(jobs) if f.startswith(job_id)]


def slurm_state(cluster, slurm_id):
    out = cluster.scontrol("show", "job", "-o", slurm_id)
    for field in out.split():
        if field.startswith("JobState="):
            return field.split("=", 1)[1]
    return ""


def test_same_as_local():
    """A small spec through Slurm: the same file names and metrics as through the local executor."""
    local = Server(SERVER, args=["--job-threads", "1"])
    try:
        lj = local.wait(submit(local, TINY)["id"])
        assert lj["state"] == "succeeded", lj
        _, _, lfiles = local.json("GET", f"/v1/jobs/{lj['id']}/files")
        _, _, lmetrics = local.json("GET", f"/v1/jobs/{lj['id']}/metrics")
        _, _, health = local.json("GET", "/v1/health")
        assert health["executor"] == "local"
    finally:
        local.stop()
    with SlurmCluster() as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1")
        try:
            _, _, health = s.json("GET", "/v1/health")
            assert health["executor"] == "slurm" and health["job_threads"] == 1, health
            job = submit(s, TINY)
            j = s.wait(job["id"], timeout=300)
            assert j["state"] == "succeeded" and j["attempts"] == 1, j
            sid = j["slurm_job_id"]
            name, state = cluster.squeue()[sid]
            assert name == f"recoat-{j['id']}" and state == "COMPLETED", (name, state)
            _, _, files = s.json("GET", f"/v1/jobs/{j['id']}/files")
            _, _, metrics = s.json("GET", f"/v1/jobs/{j['id']}/metrics")
            assert [f["name"] for f in files["files"]] == [f["name"] for f in lfiles["files"]], (files, lfiles)
            assert metrics_without_times(metrics) == metrics_without_times(lmetrics)
            by_name = {f["name"]: f for f in files["files"]}
            local_by_name = {f["name"]: f for f in lfiles["files"]}
            # The same particles to the bit (one engine thread in both).
            assert by_name["particles.csv"]["sha256"] == local_by_name["particles.csv"]["sha256"]
            folder = os.path.join(s.data, "jobs", j["id"])
            assert os.path.getsize(os.path.join(folder, ".slurm.log")) > 0  # the batch job's log, not served
            assert s.request("GET", f"/v1/jobs/{j['id']}/files/.slurm.log")[0] in (400, 404)
            assert j["wall_time"] > 0 and j["summary"], j
        finally:
            s.stop()


def test_sweep():
    """8 jobs on 2 CPUs: never more than 2 running at once, all succeed, the CSV has 8 rows."""
    with SlurmCluster(cpus=2) as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1")
        try:
            table = os.path.join(s.data, "sweep.csv")
            spec = os.path.join(s.data, "tiny.json")
            json.dump(TINY, open(spec, "w"))
            sweep = subprocess.Popen([CLIENT, "--server", s.url, "sweep", spec, "--vary", "powder.seed=1,2,3,4,5,6,7,8",
                                      "-o", table], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            most_running, seen = 0, set()
            while sweep.poll() is None:
                jobs = cluster.squeue()
                seen |= set(jobs)
                most_running = max(most_running, sum(state == "RUNNING" for _, state in jobs.values()))
                time.sleep(0.2)
            out, err = sweep.communicate()
            assert sweep.returncode == 0, (out, err)
            assert 1 <= most_running <= 2, most_running
            rows = list(csv.DictReader(open(table)))
            assert len(rows) == 8 and all(r["state"] == "succeeded" for r in rows), rows
            assert sorted(r["powder.seed"] for r in rows) == [str(i) for i in range(1, 9)]
            assert len(seen) == 8, seen  # one Slurm job per recoat job
            ids = {s.json("GET", f"/v1/jobs/{r['job']}")[2]["slurm_job_id"] for r in rows}
            assert ids == seen, (ids, seen)
        finally:
            s.stop()


def test_cancel():
    """Cancel a job still pending in Slurm and a running one: scancel, state cancelled, no files."""
    with SlurmCluster(cpus=2) as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "2")  # one job fills the node
        try:
            running = submit(s, SLOW)
            r = s.wait(running["id"], until=("running",), predicate=lambda j: j["progress"] > 0, timeout=120)
            pending = submit(s, TINY)  # after the first holds the node: it must wait
            assert 0 < r["progress"] < 1 and r["stage"] and not r["stage"].startswith("slurm:"), r
            p = s.wait(pending["id"], until=("queued",), predicate=lambda j: j["stage"].startswith("slurm: PENDING"),
                       timeout=60)
            assert p["slurm_job_id"], p
            assert slurm_state(cluster, p["slurm_job_id"]) == "PENDING"

            status, _, j = s.json("DELETE", f"/v1/jobs/{pending['id']}")
            assert status == 202, (status, j)
            j = s.wait(pending["id"], timeout=60)
            assert j["state"] == "cancelled", j
            assert slurm_state(cluster, p["slurm_job_id"]) == "CANCELLED"
            assert files_left(s, pending["id"]) == [], files_left(s, pending["id"])

            status, _, j = s.json("DELETE", f"/v1/jobs/{running['id']}")
            assert status == 202, (status, j)
            j = s.wait(running["id"], timeout=60)
            assert j["state"] == "cancelled", j
            assert slurm_state(cluster, r["slurm_job_id"]) == "CANCELLED"
            assert files_left(s, running["id"]) == [], files_left(s, running["id"])
            ps = subprocess.run(["pgrep", "-f", running["id"]], capture_output=True, text=True)
            assert ps.stdout == "", ps.stdout  # the run itself is gone, not only the record
        finally:
            s.stop()


def test_restart():
    """kill -9 of the server while Slurm runs its jobs: re-attached, not run again (attempts 1)."""
    with SlurmCluster(cpus=2) as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1")
        try:
            long = submit(s, SLOW)
            short = submit(s, with_changes(TINY, {"name": "short", "blade.speed": 0.005}))  # ~6 s on one core
            s.wait(long["id"], until=("running",), predicate=lambda j: j["progress"] > 0.05, timeout=120)
            s.wait(short["id"], until=("running",), timeout=60)
            before = s.json("GET", f"/v1/jobs/{long['id']}")[2]
            s.kill()
            # The short job finishes while no server follows it.
            t0 = time.time()
            while time.time() - t0 < 60:
                states = {state for name, state in cluster.squeue().values() if name == f"recoat-{short['id']}"}
                if states == {"COMPLETED"}:
                    break
                time.sleep(0.5)
            assert states == {"COMPLETED"}, states
            s.start()
            for job in (long, short):
                j = s.wait(job["id"], timeout=300)
                assert j["state"] == "succeeded" and j["attempts"] == 1, j
            assert s.json("GET", f"/v1/jobs/{long['id']}")[2]["slurm_job_id"] == before["slurm_job_id"]
            names = [name for name, _ in cluster.squeue().values()]
            assert sorted(names) == sorted([f"recoat-{long['id']}", f"recoat-{short['id']}"]), names
            log = open(os.path.join(s.data, "server.log")).read()
            assert '"reattached":2' in log, log[-2000:]

            # A run Slurm no longer knows and that left no result is re-queued (attempt 2). Slurm
            # forgets it here by a cold restart of slurmctld (-c) while no server follows the job.
            lost = submit(s, SLOW)
            r = s.wait(lost["id"], until=("running",), predicate=lambda j: j["progress"] > 0.05, timeout=120)
            s.kill()
            subprocess.run(["scancel", r["slurm_job_id"]], env=cluster.env, check=True)
            t0 = time.time()
            while slurm_state(cluster, r["slurm_job_id"]) != "CANCELLED" and time.time() - t0 < 60:
                time.sleep(0.5)
            cluster.restart_slurmctld(clear_jobs=True)
            assert slurm_state(cluster, r["slurm_job_id"]) == ""
            s.start()
            j = s.wait(lost["id"], timeout=300)
            assert j["state"] == "succeeded" and j["attempts"] == 2, j
            assert j["slurm_job_id"] != r["slurm_job_id"], j
        finally:
            s.stop()


def test_node_lost():
    """A node lost during a run (NODE_FAIL) is the cluster's doing, not the run's: the job is
    re-queued, waits for a node, continues from its checkpoint, and ends bit for bit as the same
    spec run straight."""
    with SlurmCluster(cpus=2) as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1", "--checkpoint-seconds", "0.5")
        try:
            job = submit(s, SLOW)
            checkpoint = os.path.join(s.data, "jobs", job["id"] + ".checkpoint")
            first = s.wait(job["id"], until=("running",), timeout=120,
                           predicate=lambda j: j["stage"] == "spread" and j["progress"] > 0.3 and os.path.exists(checkpoint))
            # slurmd, the job step and the run die at once (SIGKILL): the periodic checkpoint is what is left.
            cluster.lose_node(job["id"])
            again = s.wait(job["id"], until=("queued",), timeout=180, predicate=lambda j: j["attempts"] == 2)
            assert again["slurm_job_id"] != first["slurm_job_id"], again
            assert os.path.exists(checkpoint), "a re-queued job keeps its checkpoint"
            log = open(os.path.join(s.data, "server.log")).read()
            assert "lost the node it ran on (NODE_FAIL" in log and "re-queued" in log, log[-2000:]
            cluster.start_slurmd()  # the node comes back (ReturnToService=2) and the job runs there
            j = s.wait(job["id"], timeout=300)
            assert j["state"] == "succeeded" and j["attempts"] == 2, j
            assert "continued from a checkpoint" in j["summary"], j["summary"]
            assert not os.path.exists(checkpoint), "an ended job's checkpoint is removed"
            straight = s.wait(submit(s, dict(SLOW, name="straight"))["id"], timeout=300)
            assert straight["state"] == "succeeded" and straight["attempts"] == 1, straight
            s.assert_same_run(job["id"], straight["id"])
        finally:
            s.stop()


def test_failures():
    """Slurm's own failures end the job as failed with Slurm's reason: a lost node once the
    attempts are used up, the time limit, a batch script that cannot start."""
    with SlurmCluster(cpus=2) as cluster:
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1", "--max-run-seconds", "60", "--max-simulated-time", "100",
                         "--max-attempts", "1")
        try:
            # The node is lost during the job's only allowed run.
            job = submit(s, SLOW)
            s.wait(job["id"], until=("running",), predicate=lambda j: j["progress"] > 0.02, timeout=120)
            cluster.lose_node(job["id"])
            j = s.wait(job["id"], timeout=180)
            assert j["state"] == "failed" and "NODE_FAIL" in j["error"] and "lost the node" in j["error"], j
            assert "not retried (max_attempts 1)" in j["error"], j
            assert files_left(s, job["id"]) == [f"{job['id']}.slurm.log"], files_left(s, job["id"])
            cluster.start_slurmd()

            # Over its time limit: --max-run-seconds 60 gives --time=1 (minutes).
            job = submit(s, VERY_SLOW)
            j = s.wait(job["id"], timeout=300)
            assert j["state"] == "failed" and "TIMEOUT" in j["error"] and "time limit" in j["error"], j
            assert "TimeLimit=00:01:00" in j["error"], j
        finally:
            s.stop()
        # A batch script that cannot start (the runner is not executable on the node).
        broken = os.path.join(cluster.dir, "not-a-program")
        open(broken, "w").write("this is not a program\n")
        s = slurm_server(cluster, "--slurm-cpus-per-task", "1", "--recoat", broken)
        try:
            j = s.wait(submit(s, TINY)["id"], timeout=120)
            assert j["state"] == "failed" and "FAILED" in j["error"] and "could not start" in j["error"], j
            assert "exit code 126" in j["error"], j
        finally:
            s.stop()


def test_refused():
    """A spec the server refuses never reaches Slurm."""
    with SlurmCluster() as cluster:
        s = slurm_server(cluster, "--max-particles", "100")
        try:
            assert submit(s, TINY, expect=422)["errors"][0]["field"] == "powder.particles"
            assert submit(s, with_changes(TINY, {"blade.speed": -1}), expect=422)["errors"][0]["field"] == "blade.speed"
            status, _, _ = s.request("POST", "/v1/jobs", "{not json")
            assert status == 400
            time.sleep(1)
            assert cluster.squeue() == {}, cluster.squeue()
            assert os.listdir(os.path.join(s.data, "jobs")) == []
        finally:
            s.stop()


if missing_programs() or os.geteuid() != 0:
    why = f"needs root and Slurm (missing: {', '.join(missing_programs()) or 'none'}; uid {os.geteuid()})"
    if os.environ.get("RECOAT_REQUIRE_SLURM") == "1":  # scripts/test.sh installed it: a skip would hide a failure
        sys.exit(f"slurm test {case}: {why}, but RECOAT_REQUIRE_SLURM=1")
    print(f"skipped (slurm.{case}): {why}")
    sys.exit(SKIP)
globals()[f"test_{case}"]()
print(f"slurm test {case} passed")
