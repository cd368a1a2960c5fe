#!/usr/bin/env python3
"""A real Slurm run of the batch: a single-node cluster on localhost (munged with a fresh key,
slurmctld and slurmd as root, configuration in a temporary directory, free TCP ports), the job
array of scripts/slurm/ over corpus files as 3 tasks (--shard K/3), its merge as a dependent
job, and the merged summary compared with a local batch of the same inputs. Everything the
test starts it stops (by process id), also on failure.

  slurm_check.py CAD2SG CORPUS SCRIPTS_DIR OUT_DIR

Exit 77 (skipped) where the Slurm daemons or munged are not installed or we are not root.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from batch_check import GOOD, comparable, fail, make_inputs, sha  # noqa: E402

TASKS = 3


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(what, check, timeout):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if check():
            return
        time.sleep(0.2)
    raise RuntimeError(f"timed out waiting for {what}")


class Cluster:
    """A single-node Slurm cluster on localhost in a temporary directory: munged (a fresh
    key, its own socket), slurmctld and slurmd in the foreground as root, free TCP ports.
    stop() ends the jobs and then the daemons, by process id."""

    def __init__(self, tools):
        self.tools = tools
        self.tmp = tempfile.mkdtemp(prefix="cad2sg-slurm-")
        self.procs = []
        self.env = dict(os.environ, SLURM_CONF=os.path.join(self.tmp, "slurm.conf"))

    def start(self):
        tmp, tools = self.tmp, self.tools
        key = os.path.join(tmp, "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        sock = os.path.join(tmp, "munge.sock")
        self.procs.append(subprocess.Popen(
            [tools["munged"], "-F", "--force", f"--key-file={key}", f"--socket={sock}",
             f"--pid-file={tmp}/munged.pid", f"--log-file={tmp}/munged.log",
             f"--seed-file={tmp}/munged.seed"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        wait_for("munged", lambda: os.path.exists(sock), 10)
        host = socket.gethostname().split(".")[0]
        cpus = os.cpu_count() or 1
        for d in ("state", "spool"):
            os.makedirs(os.path.join(tmp, d))
        conf = CONF.format(host=host, tmp=tmp, sock=sock, cpus=cpus, p1=free_port(), p2=free_port())
        with open(self.env["SLURM_CONF"], "w") as f:
            f.write(conf)
        self.procs.append(subprocess.Popen([tools["slurmctld"], "-D", "-i", "-f", self.env["SLURM_CONF"]],
                                           env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        self.procs.append(subprocess.Popen([tools["slurmd"], "-D", "-f", self.env["SLURM_CONF"], "-N", host],
                                           env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))

        def idle():
            r = subprocess.run([tools["sinfo"], "-h", "-o", "%T"], env=self.env, capture_output=True, text=True)
            return r.returncode == 0 and "idle" in r.stdout
        try:
            wait_for("the node to come up idle", idle, 30)
        except RuntimeError:
            for log in ("slurmctld.log", "slurmd.log", "munged.log"):
                path = os.path.join(tmp, log)
                if os.path.exists(path):
                    print(f"--- {log}:\n" + open(path).read()[-1500:])
            raise

    def stop(self):
        tools, env = self.tools, self.env
        subprocess.run([tools["scancel"], "--full", "--user=root"], env=env, capture_output=True)
        try:
            wait_for("jobs to end", lambda: subprocess.run([tools["squeue"], "-h"], env=env, capture_output=True,
                                                           text=True).stdout.strip() == "", 15)
        except RuntimeError:
            pass
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        shutil.rmtree(self.tmp, ignore_errors=True)


CONF = """ClusterName=cad2sgtest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort={p1}
SlurmdPort={p2}
AuthType=auth/munge
AuthInfo=socket={sock}
CredType=cred/munge
StateSaveLocation={tmp}/state
SlurmdSpoolDir={tmp}/spool
SlurmctldPidFile={tmp}/slurmctld.pid
SlurmdPidFile={tmp}/slurmd.pid
SlurmctldLogFile={tmp}/slurmctld.log
SlurmdLogFile={tmp}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
MailProg=/bin/true
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""


def slurm_tools():
    return {t: shutil.which(t) for t in ("munged", "slurmctld", "slurmd", "sbatch", "sinfo", "squeue", "scancel")}


def main():
    cad2sg, corpus, scripts, out = sys.argv[1:5]
    tools = slurm_tools()
    if os.geteuid() != 0 or not all(tools.values()):
        print(f"SKIP: needs root and slurm-wlm + munge (scripts/setup.sh): {tools}")
        return 77
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    src = os.path.join(out, "in")
    make_inputs(corpus, src, 2)
    # The local reference, before the cluster starts (the machine has two cores).
    local = os.path.join(out, "local")
    p = subprocess.run([cad2sg, src, "-o", local, "--json", os.path.join(out, "local.json")],
                       capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"local batch: exit {p.returncode}: {p.stderr[-300:]}")

    t0 = time.time()
    cluster = Cluster(tools)
    env = cluster.env
    try:
        cluster.start()
        up = time.time() - t0

        # The two commands of the README.
        dest = os.path.join(out, "sharded")
        job_env = dict(env, CAD2SG=cad2sg)
        logs = os.path.join(out, "logs")
        os.makedirs(logs)
        r = subprocess.run([tools["sbatch"], "--parsable", f"--array=0-{TASKS - 1}", f"--output={logs}/%A_%a.out",
                            os.path.join(scripts, "batch-array.sbatch"), src, dest],
                           env=job_env, capture_output=True, text=True)
        if r.returncode != 0:
            fail(f"sbatch array: {r.stderr}")
        array = r.stdout.strip().split(";")[0]
        r = subprocess.run([tools["sbatch"], "--parsable", "--wait", f"--dependency=afterany:{array}",
                            f"--output={logs}/merge.out",
                            os.path.join(scripts, "batch-merge.sbatch"), dest, str(TASKS)],
                           env=job_env, capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            logs_text = "".join(open(os.path.join(logs, f)).read() for f in sorted(os.listdir(logs)))
            fail(f"merge job: exit {r.returncode}: {r.stderr}\n{logs_text[-2000:]}")
        merged = json.load(open(os.path.join(dest, "summary.json")))
        shards = [json.load(open(os.path.join(dest, ".cad2sg-batch", f"summary-{k}-of-{TASKS}.json")))
                  for k in range(1, TASKS + 1)]
        counts = [len(s["files"]) for s in shards]
        if sum(counts) != 2 * len(GOOD) or min(counts) == 0:
            fail(f"the array tasks converted {counts} files, expected {2 * len(GOOD)} in {TASKS} non-empty shards")
        if comparable(merged, dest) != comparable(json.load(open(os.path.join(out, "local.json"))), local):
            fail("the merged Slurm summary differs from the local batch's")
        for rec in merged["files"]:
            rel = os.path.relpath(rec["output"], dest)
            if sha(rec["output"]) != sha(os.path.join(local, rel)):
                fail(f"{rel}: the Slurm task wrote other bytes than the local batch")
        print(f"ok slurm: cluster up in {up:.1f} s, a {TASKS}-task array ({counts} files) and its "
              f"dependent merge equal the local batch ({time.time() - t0:.1f} s)")
        return 0
    finally:
        cluster.stop()

if __name__ == "__main__":
    sys.exit(main())
