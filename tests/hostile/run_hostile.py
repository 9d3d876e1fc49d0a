"""The service under hostile input, slow clients, limits, crashes and a full disk (issue 15).

usage: run_hostile.py CASE SERVER ROOT
CASE: corpus | limits | slow_clients | crash_cycles | disk_full
Each case starts its own recoat-server (tests/server/service.py) and exits non-zero on the
first failed check; disk_full exits 77 (skipped) where it cannot mount a tmpfs.
"""
import json
import os
import socket
import sqlite3
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "server"))
import corpus  # noqa: E402
from service import Server  # noqa: E402

case, SERVER, ROOT = sys.argv[1:4]


def send_raw(port, data, timeout=10.0, shut=False):
    """Sends bytes, returns (status or None if closed without an answer, headers, body)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        try:
            s.sendall(data)
            if shut:
                s.shutdown(socket.SHUT_WR)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server may answer and close before all of a flood is sent
        got = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            got += chunk
            head, sep, body = got.partition(b"\r\n\r\n")
            if sep:
                headers = parse_headers(head)
                if "content-length" in headers and len(body) >= int(headers["content-length"]):
                    break
    finally:
        s.close()
    if not got.startswith(b"HTTP/1.1 "):
        return None, {}, got
    head, _, body = got.partition(b"\r\n\r\n")
    headers = parse_headers(head)
    if "content-length" in headers:
        body = body[:int(headers["content-length"])]
    return int(head[9:12]), headers, body


def parse_headers(head):
    out = {}
    for line in head.split(b"\r\n")[1:]:
        k, _, v = line.decode("latin-1").partition(":")
        out[k.strip().lower()] = v.strip()
    return out


def build(method, path, headers=None, body=None, auth=True):
    lines = [f"{method} {path} HTTP/1.1", "Host: 127.0.0.1", "Connection: close"]
    h = {"Authorization": f"Bearer {corpus.TOKEN}"} if auth else {}
    if body is not None:
        h["Content-Type"] = "application/json"
    h.update(headers or {})
    lines += [f"{k}: {v}" for k, v in h.items()]
    data = body.encode() if isinstance(body, str) else body
    if data is not None:
        lines.append(f"Content-Length: {len(data)}")
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + (data or b"")


def request_of(c):
    if "raw" in c:
        auth = f"Authorization: Bearer {corpus.TOKEN}\r\n".encode() if c.get("auth", True) else b""
        return c["raw"].replace(b"{auth}", auth)
    return build(c["method"], c["path"], c.get("headers"), c.get("body"), c.get("auth", True))


def check_case(port, c):
    """None when the answer is right, else what was wrong."""
    if c.get("before"):
        method, path, headers, body = c["before"]
        send_raw(port, build(method, path, headers, body))
    t0 = time.time()
    status, headers, body = send_raw(port, request_of(c), shut=c.get("shut", False))
    took = time.time() - t0
    allowed = c["status"] if isinstance(c["status"], tuple) else (c["status"],)
    if status not in allowed:
        return f"status {status}, expected {allowed}: {body[:300]!r}"
    if took > corpus.REQUEST_TIMEOUT + 5:
        return f"answered after {took:.1f} s"
    if status is None:
        return None
    if status >= 400:
        if not headers.get("content-type", "").startswith("application/problem+json"):
            return f"not a problem document: {headers.get('content-type')} {body[:200]!r}"
        doc = json.loads(body)
        if doc.get("status") != status or not doc.get("title"):
            return f"problem document without status or title: {doc}"
        text = body.decode("utf-8")
        for leak in ("json.exception", "std::", "basic_string", "what()", "sqlite", "SQLITE"):
            if leak in text:
                return f"library words in the answer ({leak}): {text[:300]}"
        if c.get("field"):
            named = [e["field"] for e in doc.get("errors", [])]
            if c["field"] not in named:
                return f"field {c['field']} not named, errors name {named[:10]}"
        if len(body) > 64 * 1024:
            return f"a {len(body)}-byte problem document: answers must stay small"
    return None


def integrity(data_dir):
    db = sqlite3.connect(os.path.join(data_dir, "jobs.db"))
    try:
        return db.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        db.close()


def test_corpus():
    assert len(corpus.CASES) >= 60, len(corpus.CASES)
    s = Server(SERVER, args=["--token", corpus.TOKEN, "--request-timeout", str(corpus.REQUEST_TIMEOUT),
                             "--max-particles", "2000", "--job-threads", "1"])
    failures = []
    try:
        for c in corpus.CASES:
            why = check_case(s.port, c)
            print(f"{'ok  ' if why is None else 'FAIL'} {c['name']}" + ("" if why is None else f": {why}"))
            if why is not None:
                failures.append(c["name"])
            if s.proc.poll() is not None:
                raise AssertionError(f"the server died at case {c['name']!r}")
        status, _, health = s.json("GET", "/v1/health")
        assert status == 200 and health["status"] == "ok", (status, health)
        # Only the replayed key made a job: nothing else was queued by any of this.
        status, _, page = s.json("GET", "/v1/jobs", headers={"Authorization": f"Bearer {corpus.TOKEN}"})
        assert status == 200 and [j["name"] for j in page["jobs"]] == ["tiny"], page
    finally:
        s.stop()
    result = integrity(s.data)
    assert result == "ok", result
    assert not failures, f"{len(failures)} of {len(corpus.CASES)} cases failed: {failures}"
    print(f"{len(corpus.CASES)} hostile cases answered as expected; the server lives; integrity_check: {result}")


def examples(name):
    return open(os.path.join(ROOT, "examples", name)).read()


def test_limits():
    """The cost limit (particles x planned steps) and the wall-clock limit of a run."""
    s = Server(SERVER, args=["--max-run-seconds", "0.5", "--job-threads", "1"])
    try:
        status, _, health = s.json("GET", "/v1/health")
        limits = health["limits"]
        assert limits["max_particle_steps"] == 1e11 and limits["max_run_seconds"] == 0.5, limits
        # The default admits the paper's scale (reference and 4 gamma_0, the largest) ...
        for name in ("paper-reference.json", "surface-energy-4x.json"):
            status, _, job = s.json("POST", "/v1/jobs", examples(name))
            assert status == 201, (name, status, job)
            assert s.request("DELETE", f"/v1/jobs/{job['id']}")[0] in (200, 202)
        # ... and refuses a 1e-15 s step, naming the field and the factor.
        status, _, p = s.json("POST", "/v1/jobs", corpus.spec(**{"numerics.time_step": 1e-15}))
        assert status == 422, (status, p)
        err = next(e for e in p["errors"] if e["field"] == "numerics.time_step")
        assert "--max-particle-steps" in err["allowed"] and "times as much" in err["allowed"], err
        print("refused:", err["value"], "|", err["allowed"])
        # A run past --max-run-seconds fails with that reason, and the worker is free again.
        status, _, job = s.json("POST", "/v1/jobs", corpus.spec())
        assert status == 201, job
        job = s.wait(job["id"])
        assert job["state"] == "failed" and "--max-run-seconds" in job["error"], job
        assert not any(n.endswith(".partial") for n in os.listdir(os.path.join(s.data, "jobs")))
        print("failed:", job["error"])
        status, _, health = s.json("GET", "/v1/health")
        assert health["running"] == 0, health
    finally:
        s.stop()


def test_slow_clients():
    """200 connections that send half a request and wait: health and status answer at once."""
    s = Server(SERVER, args=["--token", corpus.TOKEN, "--request-timeout", "3", "--max-connections", "256"])
    socks = []
    try:
        status, _, job = s.json("POST", "/v1/jobs", corpus.spec(**{"numerics.time_step": 1e-15}),
                                {"Authorization": f"Bearer {corpus.TOKEN}"})  # refused: nothing runs
        for i in range(200):
            c = socket.create_connection(("127.0.0.1", s.port))
            c.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + corpus.TOKEN.encode() +
                      b"\r\nContent-Length: 1000\r\n\r\n{\"na" if i % 2 else
                      b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Half")
            socks.append(c)
        opened = time.time()
        time.sleep(0.3)
        latency = []
        for _ in range(20):
            t0 = time.time()
            assert s.request("GET", "/v1/health")[0] == 200
            assert s.request("GET", "/v1/jobs/0123456789abcdef", headers={"Authorization": f"Bearer {corpus.TOKEN}"})[0] == 404
            latency.append(time.time() - t0)
        print(f"health + status with 200 half-open connections: max {1000 * max(latency):.1f} ms over 20 rounds")
        assert max(latency) < 0.2, latency  # two requests per round: each well under 100 ms
        # The half-open ones end at the request timeout with 408, not later.
        answers = []
        for c in socks:
            c.settimeout(10)
            answers.append(c.recv(100))
        took = time.time() - opened
        assert all(a.startswith(b"HTTP/1.1 408") for a in answers), {a[:20] for a in answers}
        assert took < 3 + 1.5, took
        # Beyond --max-connections a connection is refused at once with 503.
        time.sleep(0.3)  # the server closes the answered ones
        idle = [socket.create_connection(("127.0.0.1", s.port)) for _ in range(280)]
        refused = 0
        for c in idle:
            c.setblocking(False)
        time.sleep(0.5)
        for c in idle:
            try:
                refused += c.recv(100).startswith(b"HTTP/1.1 503")
            except BlockingIOError:
                pass  # served: waiting for a request
            c.close()
        assert refused == 280 - 256, refused
        print(f"200 half-open connections answered 408 {took:.1f} s after they opened (--request-timeout 3); "
              f"of 280 idle connections the {refused} beyond the cap got 503 at once")
        assert s.request("GET", "/v1/health")[0] == 200
    finally:
        for c in socks:
            c.close()
        s.stop()


def sha256_file(path):
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def drain(s, auth=None, timeout=600):
    """Waits until nothing is queued or running; returns every job."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        status, _, page = s.json("GET", "/v1/jobs?limit=1000", headers=auth)
        assert status == 200, page
        if all(j["state"] not in ("queued", "running") for j in page["jobs"]):
            return page["jobs"]
        time.sleep(0.2)
    raise AssertionError("jobs still queued or running after the drain timeout")


def test_crash_cycles():
    """SIGKILL at random moments while submissions stream in: nothing lost, doubled or half-written."""
    import random
    import threading
    rng = random.Random(15)
    data = None
    accepted, sent = set(), []  # keys answered 201/200, and every key sent
    cycles = 20
    for cycle in range(cycles):
        s = Server(SERVER, data=data, args=["--job-threads", "1", "--max-attempts", "100"])
        data = s.data
        stop = threading.Event()

        def submitter():
            while not stop.is_set():
                # A key not yet answered is sent again (the client's retry after a lost answer).
                pending = [k for k in sent if k not in accepted]
                key = pending[0] if pending else f"job-{len(sent)}"
                if not pending:
                    sent.append(key)
                speed = 0.05 + 0.01 * (int(key.split("-")[1]) % 5)
                try:
                    status, _, _ = s.json("POST", "/v1/jobs", corpus.spec(name=key, **{"blade.speed": speed}),
                                          {"Idempotency-Key": key})
                except OSError:
                    return  # killed
                if status in (200, 201):
                    accepted.add(key)
                time.sleep(rng.uniform(0.3, 1.2))

        t = threading.Thread(target=submitter)
        t.start()
        time.sleep(rng.uniform(0.2, 2.5))
        s.kill()
        stop.set()
        t.join()
    s = Server(SERVER, data=data, args=["--job-threads", "1", "--max-attempts", "100"])
    try:
        jobs = drain(s)
        names = [j["name"] for j in jobs]
        for key in accepted:
            assert names.count(key) == 1, (key, names.count(key))
        assert set(names) <= set(sent), set(names) - set(sent)
        assert len(names) == len(set(names)), "a job recorded twice"
        states = {j["state"] for j in jobs}
        assert states <= {"succeeded"}, [(j["name"], j["state"], j["error"]) for j in jobs if j["state"] != "succeeded"]
        for j in jobs:
            _, _, manifest = s.json("GET", f"/v1/jobs/{j['id']}/files")
            for f in manifest["files"]:
                path = os.path.join(data, "jobs", j["id"], f["name"])
                assert sha256_file(path) == f["sha256"], (j["id"], f["name"])
        leftovers = [n for n in os.listdir(os.path.join(data, "jobs")) if n.endswith(".partial")]
        assert not leftovers, leftovers
        restarted = sum(j["attempts"] > 1 for j in jobs)
        print(f"{cycles} SIGKILL cycles: {len(sent)} keys sent, {len(accepted)} accepted, {len(jobs)} jobs, "
              f"all succeeded with verified files, {restarted} of them re-run after a kill")
        assert restarted > 0, "no kill landed during a run: the cycles test nothing"
    finally:
        s.stop()
    assert integrity(data) == "ok"


def test_disk_full():
    """The data folder on a tiny tmpfs: a job whose results do not fit fails with "no space"."""
    import subprocess
    if os.environ.get("RECOAT_IN_NAMESPACE") != "1":
        # A private mount namespace, so the tmpfs goes away with the test whatever happens.
        r = subprocess.run(["unshare", "--mount", "--propagation", "private", sys.executable, *sys.argv],
                           env=dict(os.environ, RECOAT_IN_NAMESPACE="1"))
        sys.exit(r.returncode if r.returncode in (0, 1) else 77 if r.returncode == 77 else 1)
    import tempfile
    mnt = tempfile.mkdtemp(prefix="recoat-full-")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", mnt]).returncode != 0:
        print("disk_full skipped: cannot mount a tmpfs here (needs root)")
        sys.exit(77)
    data = os.path.join(mnt, "data")
    os.mkdir(data)
    s = Server(SERVER, data=data, args=["--job-threads", "1"])
    try:
        status, _, job = s.json("POST", "/v1/jobs", corpus.spec())
        assert status == 201, job
        job = s.wait(job["id"])
        assert job["state"] == "failed" and "no space" in job["error"], job
        assert not [n for n in os.listdir(os.path.join(data, "jobs")) if n != "jobs.db"], os.listdir(os.path.join(data, "jobs"))
        print("failed:", job["error"][:160])
        assert s.request("GET", "/v1/health")[0] == 200
        assert subprocess.run(["mount", "-o", "remount,size=64m", mnt]).returncode == 0
        status, _, job = s.json("POST", "/v1/jobs", corpus.spec())
        assert status == 201, job
        job = s.wait(job["id"])
        assert job["state"] == "succeeded", job
        print("with space back, the next job succeeded")
    finally:
        s.stop()
        subprocess.run(["umount", "-l", mnt])
        os.rmdir(mnt)


globals()[f"test_{case}"]()
print(f"hostile test {case} passed")
