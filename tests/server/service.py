"""A recoat-server on an ephemeral localhost port with a temporary data folder, for the tests."""
import http.client
import json
import os
import signal
import subprocess
import tempfile
import time


def with_changes(spec, changes, separator="."):
    """A deep copy of `spec` with each value of `changes` set at its path ("powder.particles")."""
    out = json.loads(json.dumps(spec))
    for path, value in changes.items():
        node = out
        keys = path.split(separator)
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return out


class Server:
    def __init__(self, binary, data=None, args=()):
        self.binary = binary
        self.data = data or tempfile.mkdtemp(prefix="recoat-service-")
        self.args = list(args)
        self.proc = None
        self.start()

    def start(self):
        port_file = os.path.join(self.data, "port")
        if os.path.exists(port_file):
            os.remove(port_file)
        env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
        self.log = open(os.path.join(self.data, "server.log"), "a")
        self.proc = subprocess.Popen([self.binary, "--port", "0", "--port-file", port_file, "--data", self.data] + self.args,
                                     stdout=self.log, stderr=self.log, env=env)
        for _ in range(200):
            if os.path.exists(port_file):
                self.port = int(open(port_file).read())
                self.url = f"http://127.0.0.1:{self.port}"
                return
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}: {open(self.log.name).read()}")
            time.sleep(0.05)
        raise RuntimeError("server did not start")

    def request(self, method, path, body=None, headers=None, raw_path=False):
        """(status, headers dict with lower-case names, body bytes); JSON-encodes dict bodies."""
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        if isinstance(body, (dict, list)):
            body = json.dumps(body)
        c.putrequest(method, path, skip_accept_encoding=True)
        for k, v in (headers or {}).items():
            c.putheader(k, v)
        if body is not None:
            data = body.encode() if isinstance(body, str) else body
            c.putheader("Content-Type", "application/json")
            c.putheader("Content-Length", str(len(data)))
            c.endheaders(data)
        else:
            c.endheaders()
        r = c.getresponse()
        out = (r.status, {k.lower(): v for k, v in r.getheaders()}, r.read())
        c.close()
        return out

    def json(self, method, path, body=None, headers=None):
        status, h, data = self.request(method, path, body, headers)
        return status, h, (json.loads(data) if data else None)

    def wait(self, job_id, until=("succeeded", "failed", "cancelled"), timeout=600, predicate=None):
        t0 = time.time()
        while time.time() - t0 < timeout:
            status, _, job = self.json("GET", f"/v1/jobs/{job_id}")
            assert status == 200, (status, job)
            if job["state"] in until and (predicate is None or predicate(job)):
                return job
            time.sleep(0.05)
        raise AssertionError(f"job {job_id} not in {until} after {timeout} s: {job}")

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            self.proc.wait(60)

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)

    def assert_same_run(self, resumed_id, straight_id):
        """A job continued from a checkpoint ended as the same physics run straight through: the
        same metrics (the clock's aside), steps and final particles, byte for byte."""
        _, _, m = self.json("GET", f"/v1/jobs/{resumed_id}/metrics")
        _, _, m2 = self.json("GET", f"/v1/jobs/{straight_id}/metrics")
        assert m["run"]["resumed_at_step"] > 0 and m["run"]["wall_time_before_resume"] > 0, m["run"]
        assert "resumed_at_step" not in m2["run"], m2["run"]
        for key in ("packing_fraction", "layer_height", "particles", "sublayers", "reservoir_packing_fraction"):
            assert m[key] == m2[key], (key, m[key], m2[key])
        assert m["run"]["steps"] == m2["run"]["steps"] and m["run"]["simulated_time"] == m2["run"]["simulated_time"]
        status, _, a = self.request("GET", f"/v1/jobs/{resumed_id}/files/particles.csv")
        status2, _, b = self.request("GET", f"/v1/jobs/{straight_id}/files/particles.csv")
        assert status == status2 == 200 and a == b, "final particles differ from the straight run's"
        return m
