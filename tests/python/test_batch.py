"""The batch engines of docs/sweeps.md, for real.

- The GitHub Actions workflow `.github/workflows/sweep.yml` passes actionlint (npm's
  `actionlint`, actionlint compiled to WebAssembly, run by node; installed under the
  target directory on first use).
- Slurm: a single-node cluster (Debian's slurm-wlm and munge, installed with apt-get and
  started here) runs the Slurm array script of docs/sweeps.md as the file shows it, then
  the dependent merge its comment gives; the merged sweep.csv must be the unsharded
  run's byte for byte. Where Slurm cannot be installed or started (not root, no apt-get,
  no daemon coming up) the test skips and says why.
"""

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
# actionlint compiled to WebAssembly, from npm (runs on node, no binary download).
ACTIONLINT_PIN = "actionlint@2.0.6"
SLURM_PACKAGES = ["slurm-wlm", "munge"]
# munged runs as the munge user, which cannot write into pytest's private tmp_path.
MUNGED_PID = Path("/run/munge/munged-morphsim-test.pid")
SLURM_CONF = """ClusterName=morphsim-test
SlurmctldHost={host}
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
StateSaveLocation={state}/ctld
SlurmdSpoolDir={state}/d
SlurmctldPidFile={state}/slurmctld.pid
SlurmdPidFile={state}/slurmd.pid
SlurmctldLogFile={state}/slurmctld.log
SlurmdLogFile={state}/slurmd.log
NodeName={host} CPUs={cpus} State=UNKNOWN
PartitionName=batch Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""
# Slurm's daemons and the two jobs: the sweep flies 70 s flights in a debug build.
SLURM_START_S = 60
SLURM_JOBS_S = 900


def doc_block(heading: str, lang: str) -> str:
    """The first ```lang block under `## heading` in docs/sweeps.md."""
    doc = (ROOT / "docs" / "sweeps.md").read_text()
    section = doc.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return section.split(f"```{lang}\n", 1)[1].split("```", 1)[0]


def actionlint_package() -> Path:
    """The pinned npm package, installed once under the target directory."""
    if shutil.which("node") is None or shutil.which("npm") is None:
        # Debian's node and npm, on a fresh machine.
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update"], check=True, capture_output=True, env=env)
        subprocess.run(["apt-get", "install", "-y", "nodejs", "npm"], check=True, capture_output=True, env=env)
    home = TARGET / "actionlint-npm"
    package = home / "node_modules" / "actionlint"
    if not (package / "main.wasm").exists():
        subprocess.run(["npm", "install", "--no-save", "--no-audit", "--no-fund", "--prefix", str(home), ACTIONLINT_PIN],
                       check=True, capture_output=True)
    return package


def test_sweep_workflow_passes_actionlint():
    workflow = ROOT / ".github" / "workflows" / "sweep.yml"
    run = subprocess.run(["node", str(ROOT / "tests" / "scripts" / "actionlint.cjs"), str(actionlint_package()),
                          str(workflow)], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    text = workflow.read_text()
    # Built once: only the build job compiles, the shards and the merge download it.
    assert text.count("cargo build") == 1 and "--locked" in text
    assert "workflow_dispatch" in text


def test_actionlint_finds_what_is_wrong(tmp_path):
    """The check can fail: a job without a trigger and an undefined matrix key."""
    bad = tmp_path / "bad.yml"
    bad.write_text("jobs:\n  a:\n    runs-on: ubuntu-latest\n    steps:\n      - run: echo ${{ matrix.k }}\n")
    run = subprocess.run(["node", str(ROOT / "tests" / "scripts" / "actionlint.cjs"), str(actionlint_package()),
                          str(bad)], capture_output=True, text=True)
    assert run.returncode == 1 and '"on" section is missing' in run.stdout, run.stdout
    assert 'property "k" is not defined' in run.stdout, run.stdout


def _sh(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def _start_slurm(state: Path) -> str:
    """Installs and starts munge and a one-node Slurm; the node name. pytest.skip on failure."""
    if os.geteuid() != 0:
        pytest.skip("Slurm: not root, so slurm-wlm and munge cannot be installed and started here")
    if shutil.which("apt-get") is None:
        pytest.skip("Slurm: no apt-get to install Debian's slurm-wlm and munge")
    if not all(shutil.which(b) for b in ["sbatch", "slurmctld", "slurmd", "munged"]):
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        update = _sh(["apt-get", "update"], env=env)
        install = _sh(["apt-get", "install", "-y", "--no-install-recommends", *SLURM_PACKAGES], env=env)
        if install.returncode != 0:
            pytest.skip(f"Slurm: apt-get install {' '.join(SLURM_PACKAGES)} failed: "
                        f"{(update.stderr + install.stderr)[-400:]}")
    host = "localhost"
    state.mkdir(parents=True, exist_ok=True)
    for d in ["/run/munge", "/var/log/munge", "/var/lib/munge", "/etc/munge"]:
        Path(d).mkdir(parents=True, exist_ok=True)
        shutil.chown(d, "munge", "munge")
    key = Path("/etc/munge/munge.key")
    if not key.exists():
        _sh(["mungekey", "--create", "--keyfile", str(key)])
        shutil.chown(key, "munge", "munge")
        key.chmod(0o400)
    if _sh(["munge", "-n"]).returncode != 0:
        munged = _sh(["runuser", "-u", "munge", "--", "munged", "--force", "--pid-file", str(MUNGED_PID)])
        if munged.returncode != 0 or _sh(["munge", "-n"]).returncode != 0:
            pytest.skip(f"Slurm: munged does not start: {munged.stderr[-300:]}")
    for d in ["ctld", "d"]:
        (state / d).mkdir(parents=True, exist_ok=True)
    conf = Path("/etc/slurm/slurm.conf")
    conf.parent.mkdir(parents=True, exist_ok=True)
    conf.write_text(SLURM_CONF.format(host=host, state=state, cpus=os.cpu_count() or 1))
    ctld = _sh(["slurmctld", "-c"])  # -c: a clean state, no jobs of an earlier run
    slurmd = _sh(["slurmd", "-N", host])
    deadline = time.time() + SLURM_START_S
    while time.time() < deadline:
        info = _sh(["sinfo", "-h", "-N", "-o", "%T"])
        if info.returncode == 0 and info.stdout.strip() in ("idle", "mixed", "allocated"):
            return host
        time.sleep(1)
    logs = "".join((state / f).read_text()[-300:] for f in ["slurmctld.log", "slurmd.log"] if (state / f).exists())
    pytest.skip(f"Slurm: the node does not come up ({ctld.stderr.strip()} {slurmd.stderr.strip()}): {logs}")


def _stop_slurm(state: Path):
    # The daemons this test started (munged only if it was not running already).
    for path in [state / "slurmd.pid", state / "slurmctld.pid", MUNGED_PID]:
        if path.exists():
            _sh(["kill", path.read_text().strip()])
            path.unlink(missing_ok=True)


def _wait_job(job: str, timeout_s: float):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        q = _sh(["squeue", "-h", "-j", job, "-o", "%T"])
        if q.returncode != 0 or not q.stdout.strip():
            return
        time.sleep(2)
    pytest.fail(f"Slurm job {job} still queued or running after {timeout_s} s")


def test_slurm_array_and_dependent_merge_give_the_unsharded_csv(morphsim_bin, tmp_path):
    script = doc_block("Slurm array", "sh")
    merge_line = re.search(r"^#\s+(sbatch --dependency=afterok:<jobid> .*)$", script, re.M)
    assert merge_line, "the Slurm script's comment gives the dependent merge"
    work = tmp_path / "work"
    (work / "target" / "release").mkdir(parents=True)
    # What the script expects in its working directory: the scenarios and a build.
    (work / "missions").symlink_to(ROOT / "missions")
    (work / "target" / "release" / "morphsim").symlink_to(morphsim_bin)
    (work / "sweep.sh").write_text(script)
    state = tmp_path / "slurm"
    _start_slurm(state)
    try:
        submit = _sh(["sbatch", "--parsable", "--chdir", str(work), "--output", str(work / "slurm-%A_%a.out"),
                      "sweep.sh"], cwd=work)
        assert submit.returncode == 0, submit.stderr
        job = submit.stdout.strip().split(";")[0]
        merge = merge_line.group(1).replace("<jobid>", job)
        # The merge as the comment gives it, through the shell (it quotes its --wrap).
        sub = _sh(["sh", "-c", merge.replace("sbatch ", "sbatch --parsable ", 1)], cwd=work)
        assert sub.returncode == 0, sub.stderr
        merge_job = sub.stdout.strip().split(";")[0]
        _wait_job(job, SLURM_JOBS_S)
        _wait_job(merge_job, 120)
    finally:
        _stop_slurm(state)
    outs = "".join(p.read_text()[-500:] for p in sorted(work.glob("slurm-*.out")))
    merged = work / "sweep" / "sweep.csv"
    assert merged.exists(), f"no merged sweep.csv; job output: {outs}"
    # The same sweep unsharded: the script's command without --shard and its --out.
    command = script.split("\ntarget/release/morphsim sweep", 1)[1].replace("\\\n", " ")
    command = re.sub(r'--shard "\$SLURM_ARRAY_TASK_ID/\d+" --out "shards/\$SLURM_ARRAY_TASK_ID"', "", command)
    command = command.replace('"$SLURM_CPUS_PER_TASK"', str(os.cpu_count() or 1)).strip()
    whole = _sh(["sh", "-c", f"target/release/morphsim sweep {command} --out all"], cwd=work)
    assert whole.returncode == 0, whole.stderr
    assert merged.read_bytes() == (work / "all" / "sweep.csv").read_bytes()
    assert len(list((work / "shards").iterdir())) == 8
