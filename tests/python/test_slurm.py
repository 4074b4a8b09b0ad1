"""The scale-out path on a real Slurm: a single-node cluster (munged, slurmctld, slurmd from
Debian's slurm-wlm and munge, all files in a temporary folder) runs the repository's batch
script, scripts/slurm/eval-shards.sbatch, as it is, as a 4-task array job of `tuner eval
--shard I/4` over the shipped BARN worlds; `tuner merge` joins the shards, and the result
equals an unsharded `tuner eval`, bit for bit. Every daemon the test started is stopped by
its pid, whatever happens.

The README's test command installs slurm-wlm and munge when it runs as root. Without them,
or when the daemons cannot start here, the test is skipped and says why."""

import json
import os
import shutil
import signal
import socket
import subprocess
import time

import pytest

from conftest import ROOT

DAEMONS = ("munged", "slurmctld", "slurmd")
SHARDS = 4


def _find(name):
    return shutil.which(name) or next(
        (p for p in (f"/usr/sbin/{name}", f"/usr/bin/{name}") if os.access(p, os.X_OK)), None)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _tail(path, n=15):
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return "(no log)"


class Cluster:
    """munged, slurmctld and slurmd in the foreground, as children of this process."""

    def __init__(self, folder):
        self.dir = folder
        self.procs = []
        self.env = dict(os.environ, SLURM_CONF=str(folder / "slurm.conf"))

    def start(self):
        d = self.dir
        for sub in ("state", "spool", "munge"):
            (d / sub).mkdir(mode=0o700)
        key = d / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        sock = d / "munge" / "munge.socket"
        host = socket.gethostname().split(".")[0]
        cpus = os.cpu_count() or 1
        (d / "slurm.conf").write_text(f"""\
# A single-node cluster for the test, every file in {d}.
ClusterName=kobuki-test
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={sock}
CredType=cred/munge
StateSaveLocation={d / "state"}
SlurmdSpoolDir={d / "spool"}
SlurmctldPidFile={d / "slurmctld.pid"}
SlurmdPidFile={d / "slurmd.pid"}
SlurmctldLogFile={d / "slurmctld.log"}
SlurmdLogFile={d / "slurmd.log"}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=kobuki-node NodeHostname={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=test Nodes=kobuki-node Default=YES MaxTime=INFINITE State=UP
""")
        self._spawn([_find("munged"), "--foreground", "--force", f"--key-file={key}",
                     f"--socket={sock}", f"--pid-file={d / 'munge' / 'munged.pid'}",
                     f"--log-file={d / 'munged.log'}", f"--seed-file={d / 'munge' / 'munged.seed'}"],
                    d / "munged.out")
        self._wait(lambda: sock.exists(), "munged", d / "munged.log", 20)
        self._spawn([_find("slurmctld"), "-D", "-i", "-f", str(d / "slurm.conf")], d / "slurmctld.out")
        self._spawn([_find("slurmd"), "-D", "-N", "kobuki-node", "-f", str(d / "slurm.conf")],
                    d / "slurmd.out")

        def idle():
            out = subprocess.run([_find("sinfo"), "-h", "-N", "-o", "%T"], env=self.env,
                                 capture_output=True, text=True, check=False)
            return out.returncode == 0 and out.stdout.strip() in ("idle", "mixed")

        self._wait(idle, "the node to be idle", d / "slurmd.log", 60)

    def _spawn(self, argv, out):
        self.procs.append(subprocess.Popen(argv, env=self.env, stdout=out.open("w"),
                                           stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))

    def _wait(self, ready, what, log, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            dead = [p for p in self.procs if p.poll() is not None]
            if dead:
                break
            if ready():
                return
            time.sleep(0.5)
        logs = "\n".join(f"--- {p.name}\n{_tail(p)}" for p in sorted(self.dir.glob("*.log")) + sorted(self.dir.glob("*.out")))
        raise RuntimeError(f"waiting for {what} failed (exited: {[p.args[0] for p in self.procs if p.poll() is not None]})\n{logs}")

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in reversed(self.procs):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()


@pytest.fixture
def cluster(tmp_path):
    missing = [d for d in DAEMONS + ("sbatch", "sinfo") if _find(d) is None]
    if missing:
        pytest.skip(f"Slurm is not installed ({', '.join(missing)} missing): the README's test "
                    "command installs Debian's slurm-wlm and munge when it runs as root")
    c = Cluster(tmp_path / "slurm")
    c.dir.mkdir()
    try:
        try:
            c.start()
        except RuntimeError as e:
            pytest.skip(f"a single-node Slurm cluster cannot start on this machine: {e}")
        yield c
    finally:
        c.stop()
        assert all(p.poll() is not None for p in c.procs), "every daemon stopped"


def test_the_batch_script_runs_on_slurm_and_the_merge_equals_an_unsharded_eval(cluster, tmp_path):
    tuner = ROOT / "target" / "release" / "tuner"
    if not tuner.is_file():
        pytest.fail(f"{tuner} is missing: build it with `cargo build --release -p tuner`")
    worlds = ROOT / "models" / "worlds" / "barn"
    gains = ROOT / "target" / "fmu" / "slurm-gains.json"
    gains.write_text(json.dumps({"k_rho": 0.5, "k_alpha": 1.5, "k_beta": -0.3, "zeta": 0.5, "eta": 0.5,
                                 "q_star": 1.0}))
    shards = tmp_path / "shards"
    env = dict(cluster.env, GAINS=str(gains), SCENARIOS=str(worlds), SHARDS=str(shards), TUNER=str(tuner))
    out = subprocess.run(
        [_find("sbatch"), "--wait", f"--array=0-{SHARDS - 1}", "--output", str(tmp_path / "task-%a.out"),
         str(ROOT / "scripts" / "slurm" / "eval-shards.sbatch")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=900, check=False)
    logs = "\n".join(f"--- {p.name}\n{_tail(p)}" for p in sorted(tmp_path.glob("task-*.out")))
    assert out.returncode == 0, out.stdout + out.stderr + logs + _tail(cluster.dir / "slurmctld.log")
    files = sorted(shards.glob("*.json"))
    assert [f.name for f in files] == [f"{i}.json" for i in range(SHARDS)], logs
    for i, f in enumerate(files):
        assert json.loads(f.read_text())["shard"] == f"{i}/{SHARDS}"
    merged = tmp_path / "merged.json"
    subprocess.run([str(tuner), "merge", "--json", str(merged), *map(str, files)], check=True,
                   capture_output=True)
    whole = tmp_path / "whole.json"
    subprocess.run([str(tuner), "eval", "--gains", str(gains), "--json", str(whole), str(worlds)],
                   cwd=ROOT, check=True, capture_output=True)
    m, w = json.loads(merged.read_text()), json.loads(whole.read_text())
    assert m["scenarios_total"] == w["scenarios_total"] == len(list(worlds.glob("*.world")))
    # Bit for bit: JSON numbers are written with every digit, so equal text is equal bits.
    assert json.dumps(m["runs"], sort_keys=True) == json.dumps(w["runs"], sort_keys=True)
    assert json.dumps(m["summary"], sort_keys=True) == json.dumps(w["summary"], sort_keys=True)
    assert m["gains"] == w["gains"]
