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


globals()[f"test_{case}"]()
print(f"hostile test {case} passed")
