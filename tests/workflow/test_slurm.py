"""The workflow's Slurm profile on a real (one-node) Slurm: scripts/slurm_local.sh starts
munged, slurmctld and slurmd; the small study runs through workflow/profiles/slurm with
each DEM run a Slurm job of 2 MPI ranks (srun), and gives the aggregate and predictions of
the same study run locally.  A DEM job cancelled by the scheduler resumes from its
restart file when the workflow is run again."""

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.conftest import REPO, mpi_env

pytestmark = [pytest.mark.slow, pytest.mark.dem]

SLURM_DIR = Path("/tmp/tapcell-slurm-test")
STUDY = ["--config", "bootstrap=4", "ranks=2"]
# Account and partition of the local cluster on the command line, not in the shipped
# profile; accounting is off there, so the executor polls squeue.
ACCOUNT = ["--default-resources", "slurm_account=tapcell", "slurm_partition=local",
           "runtime=30", "mem_mb_per_cpu=500", "--slurm-status-command", "squeue",
           "--slurm-init-seconds-before-status-checks", "5",
           "--seconds-between-status-checks", "5"]


def slurm_env() -> dict:
    return dict(mpi_env(), SLURM_CONF=str(SLURM_DIR / "slurm.conf"),
                SLURM_LOCAL_DIR=str(SLURM_DIR))


def local_cluster(action: str) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(REPO / "scripts" / "slurm_local.sh"), action],
                          env=slurm_env(), capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def cluster():
    if os.getuid() != 0:
        pytest.skip("a local Slurm cluster needs root (scripts/slurm_local.sh)")
    started = local_cluster("start")
    assert started.returncode == 0, started.stdout + started.stderr
    yield SLURM_DIR
    stopped = local_cluster("stop")
    assert stopped.returncode == 0, stopped.stdout + stopped.stderr
    assert not SLURM_DIR.exists()
    # Nothing of the host's is left changed: no slurm.conf of ours in /etc/slurm.
    assert not Path("/etc/slurm/slurm.conf").is_symlink()


def snakemake(*args, env=None, timeout=1800):
    exe = shutil.which("snakemake")
    proc = subprocess.run([exe, "--nolock", *args], cwd=REPO, env=env or mpi_env(),
                          capture_output=True, text=True, timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


def completed_jobs(cluster) -> dict:
    """The scheduler's own record (jobcomp/filetxt): job ID -> (state, processors)."""
    text = (cluster / "jobs.txt").read_text() if (cluster / "jobs.txt").exists() else ""
    return {int(m.group(1)): (m.group(2), int(m.group(3)))
            for m in re.finditer(r"JobId=(\d+) .*?JobState=(\w+) .*?ProcCnt=(\d+)", text)}


def test_the_small_study_through_the_slurm_profile(cluster, tmp_path):
    local = tmp_path / "local"
    code, log = snakemake("--cores", "2", *STUDY, f"out={local}")
    assert code == 0, log[-4000:]

    remote = tmp_path / "slurm"
    code, log = snakemake("--profile", "workflow/profiles/slurm", *STUDY, "mpi=srun",
                          f"out={remote}", *ACCOUNT, env=slurm_env())
    assert code == 0, log[-4000:]
    jobs = completed_jobs(cluster)
    statuses = [json.loads(p.read_text()) for p in remote.glob("runs/*/*/status.json")]
    assert len(statuses) == 6
    for status in statuses:
        assert status["status"] == "ok"
        # Each DEM run was a Slurm job of 2 processors that the scheduler completed ...
        assert jobs[status["slurm_job"]] == ("COMPLETED", 2), jobs
        # ... and ran its two MPI ranks with srun inside the job.
        screen = (Path(status["dir"]) / "screen.txt").read_text()
        assert "# srun -n 2 " in screen and "2 by 1 by 1 MPI processor grid" in screen
    for name in ("aggregate.json", "predictions.json"):
        assert json.loads((remote / name).read_text()) == \
            json.loads((local / name).read_text())


def test_a_job_cancelled_by_the_scheduler_resumes(cluster, tmp_path):
    out = tmp_path / "cancelled"
    target = f"{out}/runs/pure_0.3/seed15485863/status.json"
    run = out / "runs" / "pure_0.3" / "seed15485863"
    env = slurm_env()
    proc = subprocess.Popen([shutil.which("snakemake"), "--nolock", "--profile",
                             "workflow/profiles/slurm", "--retries", "0", target, *STUDY,
                             "mpi=srun", "taps=8", f"out={out}", *ACCOUNT],
                            cwd=REPO, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    started, cancelled = time.time(), None
    while time.time() - started < 600 and cancelled is None and proc.poll() is None:
        table = run / "taps.txt"
        if table.exists() and (run / "tap.restart").exists():
            rows = [l for l in table.read_text().splitlines() if l[:1].isdigit()]
            if len(rows) >= 3:
                queue = subprocess.run(["squeue", "-h", "-o", "%i"], env=env,
                                       capture_output=True, text=True).stdout.split()
                assert queue, "the DEM run is not a job in the queue"
                subprocess.run(["scancel", queue[0]], env=env, check=True)
                cancelled = int(queue[0])
        time.sleep(0.5)
    try:
        output, _ = proc.communicate(timeout=600)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    assert cancelled is not None, "the DEM job never got to its second tap"
    assert proc.returncode != 0, output[-3000:]          # the workflow saw the job fail
    assert not (run / "status.json").exists()
    for _ in range(50):                                      # the record lags a little
        if completed_jobs(cluster).get(cancelled, ("",))[0] == "CANCELLED":
            break
        time.sleep(0.2)
    assert completed_jobs(cluster)[cancelled][0] == "CANCELLED"

    code, log = snakemake("--profile", "workflow/profiles/slurm", target, *STUDY,
                          "mpi=srun", "taps=8", f"out={out}", *ACCOUNT, env=env)
    assert code == 0, log[-4000:]
    status = json.loads((run / "status.json").read_text())
    assert status["action"] == "resumed" and status["taps_done"] == 8
    taps = [int(l.split()[0]) for l in (run / "taps.txt").read_text().splitlines()
            if l[:1].isdigit()]
    assert taps == list(range(9))
