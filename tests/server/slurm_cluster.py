"""A one-node Slurm cluster on localhost for the tests: a private slurm.conf in a temporary folder
(free ports, this machine's CPUs), munged, slurmctld and slurmd started as root and stopped by
process id. Debian's slurm-wlm 22.05 and munge (scripts/setup.sh installs them with
RECOAT_WITH_SLURM=1).

    with SlurmCluster() as cluster:
        env = cluster.env          # SLURM_CONF for sbatch, squeue, ... and for recoat-server
        cluster.lose_node("ID")    # slurmd, its steps and the runs killed: the jobs end NODE_FAIL

Run as a program it starts a cluster and waits (for trying things by hand):
    python3 tests/server/slurm_cluster.py     # prints the SLURM_CONF to export; Ctrl-C stops it
"""
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time

SKIP = 77  # ctest's SKIP_RETURN_CODE for the slurm tests


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def missing_programs():
    return [p for p in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "scancel") if not shutil.which(p)]


class SlurmCluster:
    def __init__(self, cpus=None, slurmd_timeout=6, min_job_age=300):
        self.dir = tempfile.mkdtemp(prefix="recoat-slurm-")
        self.cpus = cpus or os.cpu_count()
        self.slurmd_timeout = slurmd_timeout
        self.min_job_age = min_job_age
        self.procs = {}
        self.conf = os.path.join(self.dir, "slurm.conf")
        self.env = dict(os.environ, SLURM_CONF=self.conf)

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def __enter__(self):
        try:
            self.start()
        except Exception:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()

    def write_conf(self):
        for d in ("state", "spool", "munge", "log"):
            os.makedirs(self.path(d), exist_ok=True)
        os.chmod(self.path("munge"), 0o700)
        with open(self.path("munge", "munge.key"), "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(self.path("munge", "munge.key"), 0o400)
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // (1 << 20)
        lines = [
            "ClusterName=recoat-test",
            f"SlurmctldHost=localhost(127.0.0.1)",
            f"SlurmctldPort={free_port()}",
            f"SlurmdPort={free_port()}",
            "SlurmUser=root",
            "SlurmdUser=root",
            "AuthType=auth/munge",
            f"AuthInfo=socket={self.path('munge', 'socket')}",
            f"StateSaveLocation={self.path('state')}",
            f"SlurmdSpoolDir={self.path('spool')}",
            f"SlurmctldPidFile={self.path('slurmctld.pid')}",
            f"SlurmdPidFile={self.path('slurmd.pid')}",
            f"SlurmctldLogFile={self.path('log', 'slurmctld.log')}",
            f"SlurmdLogFile={self.path('log', 'slurmd.log')}",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_CPU",
            "MpiDefault=none",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "SwitchType=switch/none",
            "ReturnToService=2",
            f"SlurmdTimeout={self.slurmd_timeout}",
            f"MinJobAge={self.min_job_age}",
            "KillWait=5",
            "SchedulerParameters=sched_interval=2",
            f"NodeName=localhost NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={mem} State=UNKNOWN",
            "PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP",
        ]
        with open(self.conf, "w") as f:
            f.write("\n".join(lines) + "\n")

    def start(self):
        missing = missing_programs()
        if missing:
            raise RuntimeError("not installed: " + ", ".join(missing))
        if os.geteuid() != 0:
            raise RuntimeError("the test cluster runs its daemons as root")
        self.write_conf()
        m = self.path("munge")
        self.procs["munged"] = subprocess.Popen(
            ["munged", "--foreground", "--force", f"--socket={m}/socket", f"--key-file={m}/munge.key",
             f"--pid-file={m}/munged.pid", f"--log-file={m}/munged.log", f"--seed-file={m}/seed"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.wait_for(lambda: os.path.exists(f"{m}/socket"), "munged's socket")
        self.start_slurmctld()
        self.start_slurmd()

    def start_slurmctld(self, clear_jobs=False):
        self.procs["slurmctld"] = subprocess.Popen(
            ["slurmctld", "-D", "-f", self.conf, "-i"] + (["-c"] if clear_jobs else []), env=self.env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.wait_for(lambda: self.scontrol("ping").find("UP") >= 0, "slurmctld")

    def restart_slurmctld(self, clear_jobs=False):
        """A new slurmctld; with clear_jobs a cold start (-c) that forgets every job."""
        p = self.procs.pop("slurmctld")
        p.terminate()
        p.wait(30)
        self.start_slurmctld(clear_jobs)
        if "slurmd" in self.procs:
            self.wait_for(lambda: self.node_state() in ("IDLE", "MIXED", "ALLOCATED"), "the node after a restart", 60)

    def start_slurmd(self):
        self.procs["slurmd"] = subprocess.Popen(["slurmd", "-D", "-f", self.conf, "-N", "localhost"], env=self.env,
                                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.wait_for(lambda: self.node_state() in ("IDLE", "MIXED", "ALLOCATED"), "slurmd (node idle)", 60)
        # The tests count on the node offering exactly the CPUs asked for (the sweep's "never more
        # running than the CPUs"): a cluster that came up otherwise is not the one they need.
        fields = dict(f.split("=", 1) for f in self.scontrol("show", "node", "localhost", "-o").split() if "=" in f)
        assert fields.get("CPUTot") == str(self.cpus), f"the test node has CPUTot={fields.get('CPUTot')}, not {self.cpus}"
        assert fields.get("Partitions") == "test", f"the test node is in partition {fields.get('Partitions')}, not test"

    def stop_slurmd(self):
        """Kills slurmd (the job steps it started go on: they are separate processes)."""
        p = self.procs.pop("slurmd", None)
        if p:
            p.kill()
            p.wait()

    def lose_node(self, *run_patterns):
        """The node dies: slurmd, its job steps and the runs matching run_patterns (pkill -f) are
        killed at once, so nobody tells slurmctld how the jobs ended: after SlurmdTimeout it marks
        the node DOWN and the jobs NODE_FAIL."""
        self.stop_slurmd()
        subprocess.run(["pkill", "-KILL", "slurmstepd"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for pattern in run_patterns:
            subprocess.run(["pkill", "-KILL", "-f", pattern], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def node_state(self):
        out = self.scontrol("show", "node", "localhost", "-o")
        for field in out.split():
            if field.startswith("State="):
                return field[len("State="):].split("+")[0]
        return ""

    def scontrol(self, *args):
        r = subprocess.run(["scontrol", *args], env=self.env, capture_output=True, text=True, timeout=30)
        return r.stdout

    def squeue(self):
        """{job id: (name, state)} of every job slurmctld still knows."""
        r = subprocess.run(["squeue", "-h", "-t", "all", "-o", "%i|%j|%T"], env=self.env, capture_output=True,
                           text=True, timeout=30)
        jobs = {}
        for line in r.stdout.splitlines():
            i, name, state = line.split("|")
            jobs[i] = (name, state)
        return jobs

    def wait_for(self, ready, what, timeout=30):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if ready():
                return
            for name, p in self.procs.items():
                if p.poll() is not None:
                    raise RuntimeError(f"{name} exited with {p.returncode}; its log ends:\n{self.log_tail(name)}")
            time.sleep(0.2)
        raise RuntimeError(f"{what} not ready after {timeout} s; the logs end:\n" +
                           "\n".join(f"{n}: {self.log_tail(n)}" for n in ("slurmctld", "slurmd")))

    def log_tail(self, name, lines=15):
        """The end of a daemon's log (the folder goes with stop(), so failures quote it)."""
        path = self.path("munge", "munged.log") if name == "munged" else self.path("log", f"{name}.log")
        try:
            return "".join(open(path).readlines()[-lines:])
        except OSError:
            return "(no log)"

    def stop(self):
        # Every job of this private cluster is the test's: cancel them and let the node kill the runs.
        if self.procs.get("slurmctld") and self.procs["slurmctld"].poll() is None:
            subprocess.run(["scancel", "--full", "-u", "root"], env=self.env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=30)
            t0 = time.time()
            while time.time() - t0 < 15 and any(s in ("RUNNING", "COMPLETING") for _, s in self.squeue().values()):
                time.sleep(0.3)
        for name in ("slurmd", "slurmctld", "munged"):
            p = self.procs.pop(name, None)
            if p and p.poll() is None:
                p.terminate()
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        # Job steps outlive a killed slurmd: end those of this cluster (their spool is ours).
        subprocess.run(["pkill", "-KILL", "-f", self.dir], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        subprocess.run(["pkill", "-KILL", "slurmstepd"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if os.environ.get("RECOAT_KEEP_SLURM") != "1":
            shutil.rmtree(self.dir, ignore_errors=True)


if __name__ == "__main__":
    with SlurmCluster() as c:
        print(f"export SLURM_CONF={c.conf}", flush=True)
        try:
            signal.pause()
        except KeyboardInterrupt:
            pass
