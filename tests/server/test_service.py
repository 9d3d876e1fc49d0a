"""Integration tests of recoat-server and recoat-client over HTTP (issue 4).

usage: test_service.py CASE SERVER CLIENT REPO_ROOT
CASE: quick | errors | idempotency | cancel | restart | checkpoint | concurrency | api
"""
import concurrent.futures
import csv
import functools
import glob
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time

import h5py
import jsonschema

sys.path.insert(0, os.path.dirname(__file__))
from service import Server, with_changes  # noqa: E402

case, SERVER, CLIENT, ROOT = sys.argv[1:5]
SCHEMAS = os.path.join(ROOT, "schemas")
TINY = json.load(open(os.path.join(ROOT, "tests", "server", "tiny.json")))


@functools.lru_cache(maxsize=None)
def schema_store():
    return {s.get("$id"): s for s in (json.load(open(f)) for f in glob.glob(os.path.join(SCHEMAS, "*.json")))}


def validate(doc, name):
    store = schema_store()
    resolver = jsonschema.RefResolver.from_schema(store[f"https://recoat.local/schemas/{name}"], store=store)
    jsonschema.validate(doc, store[f"https://recoat.local/schemas/{name}"], resolver=resolver)


def tiny(**changes):
    return with_changes(TINY, changes, "__")


def client(server, *args):
    return subprocess.run([CLIENT, "--server", server.url, *args], capture_output=True, text=True, timeout=600)


def submit(server, spec, headers=None, expect=201):
    status, h, job = server.json("POST", "/v1/jobs", spec, headers)
    assert status == expect, (status, job)
    return job


def kept_lines(r):
    """Rows a `sweep --resume` kept from its CSV (its 'kept N/M: ...' lines)."""
    return sum(line.startswith("kept ") for line in r.stderr.splitlines())


def sha256(data):
    return hashlib.sha256(data).hexdigest()


def check_problem(status, headers, body, fields=()):
    assert headers["content-type"].startswith("application/problem+json"), headers
    doc = json.loads(body)
    validate(doc, "problem.schema.json")
    assert doc["status"] == status, doc
    got = {e["field"] for e in doc.get("errors", [])}
    for f in fields:
        assert f in got, (f, doc)
    return doc


def test_quick():
    """The quick example to success; metrics and the HDF5 file fetched and checked."""
    s = Server(SERVER, args=["--job-threads", "2"])
    try:
        spec_text = open(os.path.join(ROOT, "examples", "quick.json")).read()
        status, h, job = s.json("POST", "/v1/jobs", spec_text)
        assert status == 201 and h["location"] == f"/v1/jobs/{job['id']}", (status, h)
        validate(job, "job.schema.json")
        assert job["state"] in ("queued", "running") and job["kind"] == "recoating" and job["particles"] == 4000
        assert job["spec_hash"] == sha256(json.dumps(json.loads(spec_text), sort_keys=True, separators=(",", ":")).encode())
        seen = set()
        t0 = time.time()
        while True:
            _, _, j = s.json("GET", f"/v1/jobs/{job['id']}")
            seen.add((j["state"], j["stage"]))
            if j["state"] in ("succeeded", "failed", "cancelled"):
                break
            assert time.time() - t0 < 900, j
            time.sleep(0.5)
        assert j["state"] == "succeeded", j
        validate(j, "job.schema.json")
        assert ("running", "spread") in seen, seen  # progress was visible while it ran
        assert j["progress"] == 1.0 and j["started"] and j["finished"] and j["attempts"] == 1
        status, _, m = s.json("GET", f"/v1/jobs/{job['id']}/metrics")
        assert status == 200
        validate(m, "metrics.schema.json")
        assert 0.2 < m["packing_fraction"]["mean"] < 0.74, m
        assert m["particles"]["total"] == 4000, m["particles"]
        # Lost particles are listed, and only ever thrown out over the walls by the blade (left of
        # the reservoir's left wall at -1.8 mm or above the wall tops), never leaked below them:
        # ARCHITECTURE.md, "Where losses come from". How many is the realization's business.
        lost = m["particles"]["lost_particles"]
        assert len(lost) == m["particles"]["lost"] <= 40, m["particles"]
        assert all(q["position"][2] > 0 or q["position"][0] < -1.8e-3 for q in lost), lost
        status, _, manifest = s.json("GET", f"/v1/jobs/{job['id']}/files")
        validate(manifest, "file-manifest.schema.json")
        files = {f["name"]: f for f in manifest["files"]}
        assert {"result.h5", "metrics.json", "particles.csv", "result-particles.xmf"} <= set(files), files
        status, h, data = s.request("GET", files["result.h5"]["href"])
        assert status == 200 and len(data) == files["result.h5"]["size"] and sha256(data) == files["result.h5"]["sha256"]
        path = os.path.join(s.data, "fetched.h5")
        open(path, "wb").write(data)
        with h5py.File(path) as f:
            assert f["fields/packing_fraction/value"].shape[-1] > 0
            # Every particle is in the final set or went over into the overflow pit.
            assert len(f["final/radius"]) + m["particles"]["overflow"] == m["particles"]["total"]
            assert json.loads(f.attrs["spec"]) == json.loads(spec_text)
        status, _, data = s.request("GET", files["metrics.json"]["href"])
        assert json.loads(data) == m  # the file and the metrics route agree
    finally:
        s.stop()


def test_errors():
    """Bad specs and requests get 4xx problem documents naming each field."""
    s = Server(SERVER, args=["--max-particles", "2000", "--max-body-bytes", "4096", "--token", "sesame"])
    auth = {"Authorization": "Bearer sesame"}
    try:
        status, h, body = s.request("GET", "/v1/jobs")
        assert status == 401 and h["www-authenticate"] == "Bearer"
        check_problem(status, h, body)
        assert s.request("GET", "/v1/jobs", headers={"Authorization": "Bearer wrong"})[0] == 401
        assert s.request("GET", "/v1/health")[0] == 200  # health needs no token
        for f in sorted(glob.glob(os.path.join(SCHEMAS, "examples", "invalid", "*.json"))):
            field = os.path.basename(f)[:-5]
            status, h, body = s.request("POST", "/v1/jobs", open(f).read(), auth)
            assert status == 422, (f, status, body)
            check_problem(status, h, body, [field])
        status, h, body = s.request("POST", "/v1/jobs", {"bed": {"length": -1}, "contact": {"friction": -2}}, auth)
        check_problem(status, h, body, ["bed.length", "contact.friction"])  # every bad field at once
        status, h, body = s.request("POST", "/v1/jobs", "{not json", auth)
        assert status == 400
        check_problem(status, h, body, ["(document)"])
        status, h, body = s.request("POST", "/v1/jobs", [1, 2], auth)
        assert status == 400
        # What a JSON library lets through or reports in its own words (issue 15's table): each a
        # 400 naming the field, no library text (which may quote invalid UTF-8) in the answer.
        for text, field in (('{"powder": {"particles": 1e999}}', "powder.particles"),
                            ('{"kind": "recoating", "kind": "packing"}', "kind"),
                            ('{"powder": {"seed": 1, "seed": 2}}', "powder.seed"),
                            (b'{"name": "\xff\xfe"}', "(document)"),
                            ('{"bed":\n  {"length": }}', "(document)")):
            status, h, body = s.request("POST", "/v1/jobs", text, auth)
            assert status == 400, (text, status, body)
            doc = check_problem(status, h, body, [field])
            assert "json.exception" not in body.decode(), body
        assert "line 2, column 14" in body.decode(), body  # where the syntax error is
        status, h, body = s.request("GET", "/v1/jobs?page_token=%00%ff'", headers=auth)
        assert status == 400, (status, body)
        check_problem(status, h, body, ["page_token"])
        t0 = time.time()
        status, h, body = s.request("PATCH", "/v1/jobs", headers=auth)  # no body, no length: not waited for
        assert status == 405 and h["allow"] == "GET, POST" and time.time() - t0 < 2, (status, h, time.time() - t0)
        check_problem(status, h, body)
        status, h, body = s.request("PUT", "/v1/jobs/0123456789abcdef", "{}", auth)
        assert status == 405 and h["allow"] == "GET, DELETE", (status, h)
        assert s.request("HEAD", "/v1/health")[0] == 200
        status, h, body = s.request("POST", "/v1/jobs", tiny(powder__particles=3000), auth)
        assert status == 422
        check_problem(status, h, body, ["powder.particles"])  # this server's limit, named
        status, h, body = s.request("POST", "/v1/jobs", tiny(name="x" * 5000), auth)
        assert status == 413, status
        check_problem(status, h, body)
        status, h, body = s.request("GET", "/v1/jobs?state=done", headers=auth)
        assert status == 400
        check_problem(status, h, body, ["state"])
        status, h, body = s.request("GET", "/v1/jobs?limit=0", headers=auth)
        check_problem(status, h, body, ["limit"])
        status, h, body = s.request("GET", "/v1/jobs/0123456789abcdef", headers=auth)
        assert status == 404
        check_problem(status, h, body)
        status, h, body = s.request("GET", "/v1/nowhere", headers=auth)
        assert status == 404
        check_problem(status, h, body)
        # Nothing was queued by any of this.
        status, _, page = s.json("GET", "/v1/jobs", headers=auth)
        assert page["jobs"] == [], page
        # The client: a refused spec exits 2 and names the field; an unknown job exits 5.
        bad = os.path.join(s.data, "bad.json")
        json.dump({"bed": {"length": -1}}, open(bad, "w"))
        r = subprocess.run([CLIENT, "--server", s.url, "--token", "sesame", "submit", bad], capture_output=True, text=True)
        assert r.returncode == 2 and "bed.length" in r.stderr, (r.returncode, r.stderr)
        r = subprocess.run([CLIENT, "--server", s.url, "--token", "sesame", "status", "0123456789abcdef"], capture_output=True)
        assert r.returncode == 5, r
        r = subprocess.run([CLIENT, "--server", s.url, "list"], capture_output=True)
        assert r.returncode == 2, r  # no token: 401
    finally:
        s.stop()
    r = subprocess.run([CLIENT, "--server", s.url, "list"], capture_output=True)
    assert r.returncode == 6, r  # nothing listens any more


def test_idempotency():
    s = Server(SERVER, args=["--job-threads", "1"])
    try:
        a = submit(s, tiny(), {"Idempotency-Key": "k1"})
        status, h, b = s.json("POST", "/v1/jobs", tiny(), {"Idempotency-Key": "k1"})
        assert status == 200 and b["id"] == a["id"] and h.get("idempotent-replayed") == "true", (status, b)
        # The same spec with keys in another order and other spacing is the same body.
        reordered = json.dumps(dict(reversed(list(tiny().items()))), indent=4)
        status, _, b = s.json("POST", "/v1/jobs", reordered, {"Idempotency-Key": "k1"})
        assert status == 200 and b["id"] == a["id"]
        status, h, body = s.request("POST", "/v1/jobs", tiny(name="other"), {"Idempotency-Key": "k1"})
        assert status == 409
        check_problem(status, h, body)
        c = submit(s, tiny(), {"Idempotency-Key": "k2"})
        d = submit(s, tiny())
        assert len({a["id"], c["id"], d["id"]}) == 3
        _, _, page = s.json("GET", "/v1/jobs")
        assert [j["id"] for j in page["jobs"]] == [a["id"], c["id"], d["id"]]
        assert s.wait(a["id"])["state"] == "succeeded"
        status, _, b = s.json("POST", "/v1/jobs", tiny(), {"Idempotency-Key": "k1"})  # after it finished
        assert status == 200 and b["id"] == a["id"] and b["state"] == "succeeded"
    finally:
        s.stop()
    # A sweep run again retries exactly its jobs that failed: here the first server's wall-clock
    # limit fails the slow one, and the same sweep against a server without that limit reruns it.
    s = Server(SERVER, args=["--job-threads", "1", "--max-run-seconds", "10"])  # tiny: ~3 s; at 0.001 m/s: ~25 s
    spec = os.path.join(s.data, "sweep-spec.json")
    json.dump(tiny(), open(spec, "w"))
    sweep = ["sweep", spec, "--vary", "blade.speed=0.02,0.001", "-o", os.path.join(s.data, "sweep.csv")]
    try:
        r = client(s, *sweep)
        assert r.returncode == 3, r  # a job failed
        first = list(csv.DictReader(open(os.path.join(s.data, "sweep.csv"))))
        assert [row["state"] for row in first] == ["succeeded", "failed"], first
    finally:
        s.stop()
    s.args = ["--job-threads", "1"]
    s.start()
    try:
        r = client(s, *sweep)
        assert r.returncode == 0 and r.stderr.count("reused") == 1, r
        again = list(csv.DictReader(open(os.path.join(s.data, "sweep.csv"))))
        assert again[0]["job"] == first[0]["job"] and again[1]["job"] != first[1]["job"], (first, again)
        assert [row["state"] for row in again] == ["succeeded", "succeeded"], again
        r = client(s, *sweep)  # and a third time, everything is reused (the retry's key included)
        assert r.returncode == 0 and r.stderr.count("reused") == 2, r
    finally:
        s.stop()


def test_cancel():
    s = Server(SERVER, args=["--job-threads", "1"])
    try:
        long_spec = json.load(open(os.path.join(ROOT, "examples", "quick.json")))
        running = submit(s, long_spec)
        queued = submit(s, tiny())
        s.wait(running["id"], until=("running",), predicate=lambda j: j["progress"] > 0)
        # A queued job is cancelled at once.
        status, _, j = s.json("DELETE", f"/v1/jobs/{queued['id']}")
        assert status == 200 and j["state"] == "cancelled", (status, j)
        # A running one promptly.
        t0 = time.time()
        status, _, j = s.json("DELETE", f"/v1/jobs/{running['id']}")
        assert status == 202 and j["state"] == "running", (status, j)
        j = s.wait(running["id"], timeout=30)
        took = time.time() - t0
        assert j["state"] == "cancelled" and took < 10, (j, took)
        status, h, body = s.request("GET", f"/v1/jobs/{running['id']}/metrics")
        assert status == 409
        check_problem(status, h, body)
        assert not os.listdir(os.path.join(s.data, "jobs")), os.listdir(os.path.join(s.data, "jobs"))  # no partial files
        # The worker is free again: a new job runs; a finished job is deleted with its files.
        done = s.wait(submit(s, tiny())["id"])
        assert done["state"] == "succeeded"
        assert os.path.isdir(os.path.join(s.data, "jobs", done["id"]))
        assert s.request("DELETE", f"/v1/jobs/{done['id']}")[0] == 204
        assert s.request("GET", f"/v1/jobs/{done['id']}")[0] == 404
        assert not os.path.exists(os.path.join(s.data, "jobs", done["id"]))
        r = client(s, "cancel", queued["id"])  # deleting the cancelled job through the client
        assert r.returncode == 0 and "deleted" in r.stdout, r
    finally:
        s.stop()


def test_restart():
    """SIGKILL during a run: after a restart every job and finished result is found again."""
    s = Server(SERVER, args=["--job-threads", "1"])
    first = s.wait(submit(s, tiny(name="first"))["id"])
    assert first["state"] == "succeeded"
    _, _, manifest = s.json("GET", f"/v1/jobs/{first['id']}/files")
    victim = submit(s, tiny(name="victim", blade__speed=0.01))
    waiting = submit(s, tiny(name="waiting"))
    s.wait(victim["id"], until=("running",), predicate=lambda j: j["progress"] > 0.02)
    s.kill()
    s.start()
    try:
        _, _, again = s.json("GET", f"/v1/jobs/{first['id']}")
        assert again["state"] == "succeeded" and again["spec_hash"] == first["spec_hash"]
        _, _, manifest2 = s.json("GET", f"/v1/jobs/{first['id']}/files")
        assert manifest2 == manifest
        for f in manifest["files"]:
            status, _, data = s.request("GET", f["href"])
            assert status == 200 and sha256(data) == f["sha256"], f["name"]
        v = s.wait(victim["id"])
        assert v["state"] == "succeeded" and v["attempts"] == 2, v  # re-queued and run again
        w = s.wait(waiting["id"])
        assert w["state"] == "succeeded" and w["attempts"] == 1, w
        _, _, page = s.json("GET", "/v1/jobs")
        assert [j["id"] for j in page["jobs"]] == [first["id"], victim["id"], waiting["id"]]
        log = open(os.path.join(s.data, "server.log")).read()
        assert '"to":"queued"' in log and "re-queued" in log
        assert not glob.glob(os.path.join(s.data, "jobs", "*.partial"))
    finally:
        s.stop()


def test_checkpoint():
    """A job cut short twice (SIGKILL after a periodic checkpoint, then a clean stop, which keeps
    one where the run was) continues each time and ends bit for bit as the same spec run straight."""
    s = Server(SERVER, args=["--job-threads", "1", "--checkpoint-seconds", "0.3"])
    try:
        spec = tiny(name="victim", blade__speed=0.005)
        victim = submit(s, spec)
        checkpoint = os.path.join(s.data, "jobs", victim["id"] + ".checkpoint")
        s.wait(victim["id"], until=("running",), predicate=lambda j: j["stage"] == "spread" and os.path.exists(checkpoint))
        s.kill()  # no chance to save: the periodic checkpoint is what is left
        assert os.path.exists(checkpoint)
        s.start()
        s.wait(victim["id"], until=("running",), predicate=lambda j: j["attempts"] == 2 and j["progress"] > 0.7)
        s.stop()  # a clean stop: the run is cancelled and saves where it was
        assert os.path.exists(checkpoint)
        stopped_at = os.path.getmtime(checkpoint)
        s.start()
        v = s.wait(victim["id"])
        assert v["state"] == "succeeded" and v["attempts"] == 3, v
        assert not os.path.exists(checkpoint), "an ended job's checkpoint is removed"
        assert "continued from a checkpoint" in v["summary"], v["summary"]
        assert stopped_at > 0

        # The same physics run straight through (another name, so another job).
        straight = s.wait(submit(s, dict(spec, name="straight"))["id"])
        assert straight["state"] == "succeeded", straight
        validate(s.assert_same_run(victim["id"], straight["id"]), "metrics.schema.json")
        assert not glob.glob(os.path.join(s.data, "jobs", "*.checkpoint"))
    finally:
        s.stop()


def test_concurrency():
    """50 concurrent submissions: each accepted (201) or refused (503); none lost or duplicated."""
    s = Server(SERVER, args=["--max-queue", "10", "--job-threads", "1"])
    try:
        def post(n):
            return s.request("POST", "/v1/jobs", tiny(name=f"c{n}"))
        with concurrent.futures.ThreadPoolExecutor(50) as pool:
            results = list(pool.map(post, range(50)))
        accepted = [json.loads(b) for st, h, b in results if st == 201]
        refused = [(st, h, b) for st, h, b in results if st != 201]
        for st, h, b in refused:
            assert st == 503 and int(h["retry-after"]) > 0, (st, h)
            check_problem(st, h, b)
        assert 10 <= len(accepted) < 50, len(accepted)
        ids = [j["id"] for j in accepted]
        assert len(set(ids)) == len(ids)
        listed, token = [], None
        while True:  # pages of 7
            _, _, page = s.json("GET", "/v1/jobs?limit=7" + (f"&page_token={token}" if token else ""))
            listed += page["jobs"]
            token = page["next_page_token"]
            if token is None:
                break
        assert sorted(j["id"] for j in listed) == sorted(ids), (len(listed), len(ids))
        assert sorted(j["name"] for j in listed) == sorted(j["name"] for j in accepted)
        _, _, q = s.json("GET", "/v1/jobs?state=queued&limit=1000")
        assert all(j["state"] == "queued" for j in q["jobs"])
    finally:
        s.stop()


def test_api():
    """OpenAPI matches the routes and the schemas; files are safe; the client fetches and sweeps."""
    s = Server(SERVER, args=["--job-threads", "1"])
    try:
        _, _, doc = s.json("GET", "/v1/openapi.json")
        assert doc["openapi"].startswith("3.1")
        refs = set()

        def collect(node):
            if isinstance(node, dict):
                for k, v in node.items():
                    if k == "$ref" and v.startswith("/v1/schemas/"):
                        refs.add(v)
                    collect(v)
            elif isinstance(node, list):
                for v in node:
                    collect(v)
        collect(doc)
        served = {n["name"] for n in s.json("GET", "/v1/schemas")[2]["schemas"]}
        on_disk = {os.path.basename(f) for f in glob.glob(os.path.join(SCHEMAS, "*.json"))}
        assert served == on_disk, (served, on_disk)
        for name in ["job.schema.json", "problem.schema.json", "metrics.schema.json", "file-manifest.schema.json",
                     "job-list.schema.json", "recoating-spec.schema.json"]:
            assert f"/v1/schemas/{name}" in refs, name  # the document refers to the schemas
        for ref in refs:
            status, _, body = s.request("GET", ref)
            assert status == 200, ref
            assert json.loads(body) == json.load(open(os.path.join(SCHEMAS, ref.rsplit("/", 1)[1])))
            jsonschema.Draft202012Validator.check_schema(json.loads(body))

        job = s.wait(submit(s, tiny())["id"])
        assert job["state"] == "succeeded"
        jid = job["id"]
        validate(job, "job.schema.json")
        _, _, m = s.json("GET", f"/v1/jobs/{jid}/metrics")
        assert job["warnings"] == m["warnings"], (job["warnings"], m["warnings"])  # the job says what its metrics say
        status, _, spec_back = s.json("GET", f"/v1/jobs/{jid}/spec")  # the submitted document, verbatim
        assert status == 200 and spec_back == tiny(), spec_back
        # Every documented path answers (an unknown job: 404 from the route, not a missing route).
        for path, ops in doc["paths"].items():
            concrete = path.replace("{id}", jid).replace("{name}", "metrics.json").replace(
                "/v1/schemas/metrics.json", "/v1/schemas/job.schema.json")
            for method in ops:
                if method in ("get",):
                    status, _, _ = s.request("GET", concrete)
                    assert status in (200, 206), (path, status)
        status, _, body = s.request("GET", "/v1/jobs/ffffffffffffffff/files")
        assert status == 404 and "No such job" in json.loads(body)["title"]
        status, h, body = s.request("PUT", "/v1/jobs", {})
        assert status == 405 and h["allow"] == "GET, POST", (status, h)
        check_problem(status, h, body)
        assert s.request("DELETE", "/v1/health")[0] == 405

        # Files: ranges, and nothing outside the job's folder.
        _, _, manifest = s.json("GET", f"/v1/jobs/{jid}/files")
        m = next(f for f in manifest["files"] if f["name"] == "metrics.json")
        status, h, whole = s.request("GET", m["href"])
        status, h, part = s.request("GET", m["href"], headers={"Range": "bytes=5-24"})
        assert status == 206 and part == whole[5:25] and h["content-range"] == f"bytes 5-24/{len(whole)}", (status, h)
        for bad in ["..%2F..%2Fjobs.db", "../../jobs.db", "..", "%2e%2e%2fjobs.db", ".hidden", "..%2Fport",
                    "%2Fetc%2Fpasswd", "metrics.json%00.txt"]:
            status, _, body = s.request("GET", f"/v1/jobs/{jid}/files/{bad}")
            assert status in (400, 404), (bad, status)
            assert b"SQLite format" not in body and b"root:" not in body
        assert s.request("GET", f"/v1/jobs/{jid}/files/nothere.h5")[0] == 404

        # The client: fetch verifies every checksum; sweep writes one CSV row per combination.
        out = os.path.join(s.data, "fetched")
        r = client(s, "fetch", jid, "-o", out)
        assert r.returncode == 0, r
        for f in manifest["files"]:
            assert sha256(open(os.path.join(out, f["name"]), "rb").read()) == f["sha256"]
        spec = os.path.join(s.data, "tiny.json")
        json.dump(tiny(), open(spec, "w"))
        table = os.path.join(s.data, "sweep.csv")
        r = client(s, "sweep", spec, "--vary", "blade.speed=0.02,0.04", "--vary", "powder.seed=3", "-o", table)
        assert r.returncode == 0, r
        rows = list(csv.DictReader(open(table)))
        assert [row["blade.speed"] for row in rows] == ["0.02", "0.04"] and all(row["state"] == "succeeded" for row in rows)
        assert all(0.1 < float(row["packing_fraction.mean"]) < 0.74 for row in rows), rows
        # The 0.02 m/s row is the tiny job again: the same metrics (the engine is deterministic).
        status, _, first = s.json("GET", f"/v1/jobs/{jid}/metrics")
        assert float(rows[0]["packing_fraction.mean"]) == first["packing_fraction"]["mean"]
        # ... though both sweep jobs loaded the tiny job's settled reservoir from the cache.
        assert first["run"]["settled_bed_reused"] is False
        assert [row["run.settled_bed_reused"] for row in rows] == ["true", "true"], rows
        # Per-particle lists become counts, not one column per lost particle and coordinate.
        assert "particles.lost_particles.count" in rows[0] and not any(".lost_particles.0" in k for k in rows[0]), rows[0]
        # The same sweep again reuses its jobs (keys from the canonical spec): no new job, the same CSV.
        jobs_before = s.json("GET", "/v1/jobs?limit=1000")[2]["jobs"]
        again = os.path.join(s.data, "sweep-again.csv")
        r = client(s, "sweep", spec, "--vary", "blade.speed=0.02,0.04", "--vary", "powder.seed=3", "-o", again)
        assert r.returncode == 0 and r.stderr.count("reused") == 2, r
        assert open(again).read() == open(table).read()
        assert s.json("GET", "/v1/jobs?limit=1000")[2]["jobs"] == jobs_before
        # A job gone from the server (deleted) is submitted anew; the other is still reused.
        assert s.request("DELETE", f"/v1/jobs/{rows[1]['job']}")[0] == 204
        r = client(s, "sweep", spec, "--vary", "blade.speed=0.02,0.04", "--vary", "powder.seed=3", "-o", again)
        assert r.returncode == 0 and r.stderr.count("reused") == 1, r
        rows_again = list(csv.DictReader(open(again)))
        assert rows_again[0]["job"] == rows[0]["job"] and rows_again[1]["job"] != rows[1]["job"], (rows, rows_again)
        assert rows_again[1]["packing_fraction.mean"] == rows[1]["packing_fraction.mean"]  # deterministic
        assert all(len(row["spec_sha256"]) == 64 for row in rows_again), rows_again
    finally:
        s.stop()
    # --resume on another server (a new machine): the CSV's succeeded rows are kept as they are
    # and never submitted; a row that is not succeeded (here edited to failed) runs again.
    other = Server(SERVER, args=["--job-threads", "1"])
    try:
        kept = os.path.join(other.data, "kept.csv")
        text = open(again).read()
        open(kept, "w").write(text)
        r = client(other, "sweep", spec, "--vary", "blade.speed=0.02,0.04", "--vary", "powder.seed=3", "-o", kept, "--resume")
        assert r.returncode == 0 and kept_lines(r) == 2, r
        assert other.json("GET", "/v1/jobs")[2]["jobs"] == []  # nothing reached this server
        assert list(csv.DictReader(open(kept))) == rows_again
        lines = text.splitlines()
        lines[2] = lines[2].replace(",succeeded,", ",failed,", 1)
        open(kept, "w").write("\n".join(lines) + "\n")
        r = client(other, "sweep", spec, "--vary", "blade.speed=0.02,0.04", "--vary", "powder.seed=3", "-o", kept, "--resume")
        assert r.returncode == 0 and kept_lines(r) == 1, r
        redone = list(csv.DictReader(open(kept)))
        assert [j["id"] for j in other.json("GET", "/v1/jobs")[2]["jobs"]] == [redone[1]["job"]], redone
        assert redone[1]["packing_fraction.mean"] == rows_again[1]["packing_fraction.mean"]  # the same run again
        r = client(other, "sweep", spec, "--vary", "blade.speed=0.02", "-o", os.path.join(other.data, "x.csv"), "--resume")
        assert r.returncode == 0, r  # no earlier CSV: a plain sweep
    finally:
        other.stop()
    s = Server(SERVER, data=s.data, args=["--job-threads", "1"])
    try:
        beds = os.listdir(os.path.join(s.data, "settled-beds"))
        assert len(beds) == 1 and beds[0].endswith(".bed"), beds
        r = client(s, "--json", "submit", spec, "--wait")
        assert r.returncode == 0 and json.loads(r.stdout)["state"] == "succeeded", r
    finally:
        s.stop()
    # A run that warns (200 particles hold less than the dose) says so in its job and in the
    # client's report of it, as `recoat run` would (a server of its own: its settled bed is another).
    s = Server(SERVER, args=["--job-threads", "1"])
    try:
        short = s.wait(submit(s, tiny(powder__particles=200, blade__speed=0.1))["id"])
        assert short["state"] == "succeeded", short
        validate(short, "job.schema.json")
        assert any(w.startswith("dose:") for w in short["warnings"]), short
        for args in (("status", short["id"]), ("wait", short["id"])):
            r = client(s, *args)
            assert r.returncode == 0 and any(line.startswith("warning: dose:") for line in r.stdout.splitlines()), r
    finally:
        s.stop()


globals()[f"test_{case}"]()
print(f"service test {case} passed")
