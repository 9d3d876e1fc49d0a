"""The hostile corpus: requests a careless or hostile client sends, each with the status it must
get and, where the answer is a problem document, the field it must name.

A case is a dict:
  name     what it tries
  method, path, headers, body   the request (body: str or bytes; headers added to Host,
           Connection: close, Content-Length when a body is given, and the bearer token)
  raw      bytes sent as they are instead (the token is put where {auth} stands)
  auth     False: no Authorization header
  status   the status it must get (a tuple: any of them; None: the server may just close)
  field    the field the problem document must name
  before   a request (method, path, headers, body) sent first, for replays
The runner (run_hostile.py corpus) sends each to one server, then checks that the server is
alive and that its job store passes SQLite's integrity check.
"""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "server"))
from service import with_changes  # noqa: E402

TOKEN = "sesame"
REQUEST_TIMEOUT = 1  # [s] the corpus server's --request-timeout
TINY = json.load(open(os.path.join(os.path.dirname(__file__), "..", "server", "tiny.json")))


def spec(**changes):
    """TINY with changes at dotted paths ("powder.particles": 1e12, say), as JSON text."""
    return json.dumps(with_changes(TINY, changes))


def with_text(path, literal):
    """TINY with the raw JSON text `literal` at a dotted path (literals JSON cannot encode)."""
    marker = "\"__HOSTILE__\""
    return spec(**{path: "__HOSTILE__"}).replace(marker, literal)


def post(name, body, status, field=None, **extra):
    return dict(name=name, method="POST", path="/v1/jobs", body=body, status=status, field=field, **extra)


def get(name, path, status, field=None, **extra):
    return dict(name=name, method="GET", path=path, status=status, field=field, **extra)


def raw(name, data, status, **extra):
    return dict(name=name, raw=data, status=status, **extra)


ID = "0123456789abcdef"
CASES = [
    # The table.
    post("particles 1e999", with_text("powder.particles", "1e999"), 400, "powder.particles"),
    post("invalid UTF-8 in a string", b'{"kind": "recoating", "name": "\xff\xfe"}', 400, "(document)"),
    get("page token with NUL, 0xff and a quote", "/v1/jobs?page_token=%00%ff'", 400, "page_token"),
    post("duplicate kind", '{"kind": "recoating", "kind": "packing"}', 400, "kind"),
    post("time step 1e-15 s", spec(**{"numerics.time_step": 1e-15}), 422, "numerics.time_step"),
    dict(name="PATCH with no body", method="PATCH", path="/v1/jobs", status=405),
    # Numbers out of range, of the wrong kind or beyond a double.
    post("negative particles", spec(**{"powder.particles": -1}), 422, "powder.particles"),
    post("fractional particles", spec(**{"powder.particles": 1.5}), 422, "powder.particles"),
    post("1e12 particles", spec(**{"powder.particles": 1e12}), 422, "powder.particles"),
    post("zero bed length", spec(**{"bed.length": 0}), 422, "bed.length"),
    post("bed length -1e308", spec(**{"bed.length": -1e308}), 422, "bed.length"),
    post("blade speed 1e308", spec(**{"blade.speed": 1e308}), 422, "blade.speed"),
    post("friction -2", spec(**{"contact.friction": -2}), 422, "contact.friction"),
    post("negative seed", spec(**{"powder.seed": -1}), 422, "powder.seed"),
    post("seed beyond 64 bits", with_text("powder.seed", "18446744073709551616"), 422, "powder.seed"),
    post("time step 2 s", spec(**{"numerics.time_step": 2}), 422, "numerics.time_step"),
    post("negative time step", spec(**{"numerics.time_step": -1e-6}), 422, "numerics.time_step"),
    post("bed length underflowing to 0", with_text("bed.length", "1e-400"), 422, "bed.length"),
    post("a 400-digit number", with_text("bed.length", "1" * 400), 400, "bed.length"),
    post("exponent 1e99999999999", with_text("blade.speed", "1e99999999999"), 400, "blade.speed"),
    # NaN-like literals and values of the wrong type.
    post("bare NaN", with_text("bed.length", "NaN"), 400, "(document)"),
    post("bare Infinity", with_text("bed.length", "Infinity"), 400, "(document)"),
    post("bare -Infinity", with_text("blade.speed", "-Infinity"), 400, "(document)"),
    post("the string NaN", spec(**{"bed.length": "NaN"}), 422, "bed.length"),
    post("a number as a string", spec(**{"powder.particles": "1e3"}), 422, "powder.particles"),
    post("an object for a number", spec(**{"bed.length": {}}), 422, "bed.length"),
    post("true for a count", spec(**{"powder.particles": True}), 422, "powder.particles"),
    post("unknown kind", spec(kind="foo"), 422, "kind"),
    post("kind a number", spec(kind=7), 422, "kind"),
    post("name a number", spec(name=5), 422, "name"),
    post("name with control characters", spec(name="a\u0000b\u001b[31m"), 422, "name"),
    # Nesting.
    post("100,000-deep arrays", "[" * 100000 + "]" * 100000, 400, "[0]" * 32),
    post("100,000-deep objects", '{"a":' * 100000 + "1" + "}" * 100000, 400, "a" + ".a" * 31),
    post("520,000-deep arrays", "[" * 520000, 400, "[0]" * 32),
    post("1,000-deep arrays in a field", with_text("bed", "[" * 1000 + "]" * 1000), 400, "bed" + "[0]" * 31),
    # Huge strings and arrays, within and beyond the body limit.
    post("a 900 kB name", spec(name="x" * 900000), 422, "name"),
    post("a body beyond --max-body-bytes", spec(description="x" * 1100000), 413),
    post("100,000 numbers in an unknown field", with_text("extra", json.dumps(list(range(100000)))), 422, "extra"),
    post("100,000 unknown fields", json.dumps({f"k{i}": i for i in range(60000)}), 422, "k0"),
    post("powder an array", spec(powder=[1, 2, 3]), 422, "powder"),
    post("empty body", "", 400, "(document)"),
    post("null document", "null", 400, "(document)"),
    post("array document", "[]", 400, "(document)"),
    post("string document", '"recoating"', 400, "(document)"),
    post("trailing garbage", spec() + " x", 400, "(document)"),
    post("a comment", "/* hi */" + spec(), 400, "(document)"),
    post("lone surrogate escape", spec(name="__S__").replace("__S__", "\\ud800"), 400, "(document)"),
    # Content types.
    post("text/plain", spec(), 415, "Content-Type", headers={"Content-Type": "text/plain"}),
    post("form-urlencoded", "a=1", 415, "Content-Type", headers={"Content-Type": "application/x-www-form-urlencoded"}),
    post("multipart", "--b\r\n\r\n{}\r\n--b--", 415, "Content-Type", headers={"Content-Type": "multipart/form-data; boundary=b"}),
    post("JSON with a charset is fine", spec(**{"bed.length": -1}), 422, "bed.length",
         headers={"Content-Type": "application/json; charset=utf-8"}),
    # Chunked, truncated and contradictory bodies.
    raw("chunked body", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Content-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n5\r\n{\"bed\r\n" +
        (lambda t: f"{len(t):x}\r\n{t}\r\n0\r\n\r\n".encode())('": {"length": -1}}'), 422, field="bed.length"),
    raw("chunk size not hex", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Transfer-Encoding: chunked\r\n"
        b"Connection: close\r\n\r\nzz\r\n{}\r\n0\r\n\r\n", 400),
    raw("chunked body cut off", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Transfer-Encoding: chunked\r\n"
        b"Connection: close\r\n\r\n100\r\n{\"kind\"", (400, 408, None), shut=True),
    raw("body shorter than Content-Length, then silence", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}"
        b"Content-Length: 100\r\n\r\n{\"kind\"", (400, 408)),
    raw("headers never finished", b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: 1\r\n", (400, 408, None)),
    raw("negative Content-Length", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Content-Length: -1\r\n"
        b"Connection: close\r\n\r\n{}", (400, 413)),
    raw("Content-Length beyond 64 bits", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}"
        b"Content-Length: 99999999999999999999999\r\nConnection: close\r\n\r\n{}", (400, 413)),
    raw("two different Content-Lengths", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Content-Length: 2\r\n"
        b"Content-Length: 40\r\nConnection: close\r\n\r\n{}", (400, 413)),
    raw("Content-Length and chunked at once", b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\n{auth}Content-Length: 4\r\n"
        b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n0\r\n\r\n", (400,)),
    # Header floods and broken request lines.
    raw("10,000 headers", b"GET /v1/health HTTP/1.1\r\nHost: x\r\n" + b"X-A: b\r\n" * 10000 + b"Connection: close\r\n\r\n",
        (400, 431)),
    raw("a 100 kB header", b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 100000 + b"\r\nConnection: close\r\n\r\n",
        (400, 431)),
    raw("a 100 kB path", b"GET /v1/" + b"a" * 100000 + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", (400, 414)),
    # httplib skips a header line it cannot parse; either answer is safe.
    raw("a header without a colon", b"GET /v1/health HTTP/1.1\r\nHost: x\r\nNoColonHere\r\nConnection: close\r\n\r\n",
        (200, 400)),
    raw("HTTP/0.9", b"GET /v1/health\r\n\r\n", (400, None)),
    raw("HTTP/2 preface", b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n", (400, 405, 505, None)),
    raw("binary garbage", bytes(range(256)) * 4 + b"\r\n\r\n", (400, None)),
    raw("unknown method", b"BREW /v1/jobs HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", (400, 405)),
    dict(name="OPTIONS", method="OPTIONS", path="/v1/jobs", status=405),
    dict(name="PUT on a job", method="PUT", path=f"/v1/jobs/{ID}", body="{}", status=405),
    dict(name="DELETE on the list", method="DELETE", path="/v1/jobs", status=405),
    # Traversal and encoding tricks in every path parameter.
    get("job id with ../", "/v1/jobs/..%2f..%2fjobs.db", 404),
    get("job id in capitals", "/v1/jobs/0123456789ABCDEF", 404),
    get("job id with NUL", "/v1/jobs/%00", 404),
    get("job id too long", f"/v1/jobs/{ID}0", 404),
    get("job id that does not exist", f"/v1/jobs/{ID}", 404),
    dict(name="DELETE of no job", method="DELETE", path=f"/v1/jobs/{ID}", status=404),
    get("metrics of no job", f"/v1/jobs/{ID}/metrics", 404),
    get("file name with ../", f"/v1/jobs/{ID}/files/..%2F..%2Fjobs.db", (400, 404)),
    get("file name absolute", f"/v1/jobs/{ID}/files/%2Fetc%2Fpasswd", (400, 404)),
    get("file name with NUL", f"/v1/jobs/{ID}/files/metrics.json%00.txt", (400, 404)),
    get("file name hidden", f"/v1/jobs/{ID}/files/.partial", (400, 404)),
    get("schema name with ../", "/v1/schemas/..%2F..%2Fetc%2Fpasswd", 404),
    get("schema name ..", "/v1/schemas/%2e%2e", 404),
    get("double slash", "//v1/health", 404),
    get("dot segments", "/v1/health/../jobs", 404),
    get("state in invalid UTF-8", "/v1/jobs?state=%ff", 400, "state"),
    get("limit 1e3", "/v1/jobs?limit=1e3", 400, "limit"),
    get("limit beyond 64 bits", "/v1/jobs?limit=99999999999999999999", 400, "limit"),
    get("limit -1", "/v1/jobs?limit=-1", 400, "limit"),
    get("page token -5", "/v1/jobs?page_token=-5", 400, "page_token"),
    get("page token with SQL", "/v1/jobs?page_token=1%20OR%20true--", 400, "page_token"),
    # Bad tokens.
    get("no Authorization", "/v1/jobs", 401, auth=False),
    get("Bearer and no token", "/v1/jobs", 401, auth=False, headers={"Authorization": "Bearer"}),
    get("Basic credentials", "/v1/jobs", 401, auth=False, headers={"Authorization": "Basic c2VzYW1l"}),
    get("token with one more character", "/v1/jobs", 401, auth=False, headers={"Authorization": f"Bearer {TOKEN}x"}),
    get("token in the wrong case", "/v1/jobs", 401, auth=False, headers={"Authorization": f"Bearer {TOKEN.upper()}"}),
    get("token prefix", "/v1/jobs", 401, auth=False, headers={"Authorization": f"Bearer {TOKEN[:3]}"}),
    # Beyond httplib's 8192-byte header line: refused as unreadable, never compared.
    get("10 kB token", "/v1/jobs", (400, 401), auth=False, headers={"Authorization": "Bearer " + "s" * 10000}),
    post("spec without a token", spec(), 401, auth=False),
    # Idempotency keys replayed with other bodies.
    post("same key, other body", spec(**{"blade.speed": 0.03}), 409, headers={"Idempotency-Key": "k-replay"},
         before=("POST", "/v1/jobs", {"Idempotency-Key": "k-replay"}, spec(**{"blade.speed": 0.02}))),
    post("same key, same body", spec(**{"blade.speed": 0.02}), 200, headers={"Idempotency-Key": "k-replay"}),
    post("same key, same spec re-ordered", json.dumps(dict(reversed(list(json.loads(spec(**{"blade.speed": 0.02})).items())))),
         200, headers={"Idempotency-Key": "k-replay"}),
    post("key of 201 characters", spec(), 400, "Idempotency-Key", headers={"Idempotency-Key": "k" * 201}),
]

# The corpus checks itself on import, so a malformed case fails the run instead of testing
# nothing: unique names, a request or raw bytes, statuses that are HTTP codes, a field only
# where a problem document is expected.
_names = [c["name"] for c in CASES]
assert len(_names) == len(set(_names)), [n for n in _names if _names.count(n) > 1]
for _c in CASES:
    assert ("raw" in _c) != ("method" in _c and "path" in _c), _c["name"]
    _statuses = _c["status"] if isinstance(_c["status"], tuple) else (_c["status"],)
    assert _statuses and all(s is None or 100 <= s <= 599 for s in _statuses), _c["name"]
    assert not _c.get("field") or all(s is not None and s >= 400 for s in _statuses), _c["name"]
    assert "raw" not in _c or isinstance(_c["raw"], bytes), _c["name"]
