"""The Table 1 eval sweep on a real (single-node) SLURM cluster through hydra-submitit-launcher gives the
same metrics and episodes as the local run. The cluster is started by scripts/slurm_cluster.sh (make
slurm-up); where it cannot start (no slurm-wlm/munge, not root, daemons refuse) the test is skipped and
says why."""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "slurm_cluster.sh"
POLICIES = "orca,sg_hdrl,lm_sarl"
EPISODES = 20
VOLATILE = ("wall_time_s", "command")  # the clock, and the launcher's command line

log = logging.getLogger(__name__)


@pytest.fixture(scope="module")
def cluster():
    missing = [d for d in ("slurmctld", "slurmd", "munged", "sbatch") if shutil.which(d) is None]
    if missing:
        pytest.skip(f"SLURM is not installed ({', '.join(missing)} missing): `make slurm-up` installs it as root")
    if os.geteuid() != 0:
        pytest.skip("the single-node cluster runs its daemons as root, and this is not root")
    running = subprocess.run(["sinfo", "-h"], capture_output=True, text=True).returncode == 0
    up = subprocess.run([str(SCRIPT), "up"], capture_output=True, text=True, timeout=300)
    if up.returncode != 0:
        pytest.skip(f"SLURM could not start here: {(up.stderr or up.stdout).strip()[-500:]}")
    yield
    if not running:
        subprocess.run([str(SCRIPT), "down"], capture_output=True, timeout=120)


def sweep(out: Path, *launcher: str) -> float:
    start = time.perf_counter()
    subprocess.run(
        [
            sys.executable, "-m", "sgnav.eval", "-m", "--config-dir", str(ROOT / "experiments" / "sweeps"),
            "--config-name", "table1", f"policy={POLICIES}", f"eval.episodes={EPISODES}",
            f"eval.out={out}/results/${{table1.run}}", f"hydra.sweep.dir={out}/multirun", *launcher,
        ],
        cwd=ROOT, check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    return time.perf_counter() - start


def results(out: Path) -> dict[str, tuple[dict, str]]:
    found = {}
    for run in sorted((out / "results").iterdir()):
        metrics = json.loads((run / "metrics.json").read_text())
        found[run.name] = ({k: v for k, v in metrics.items() if k not in VOLATILE}, (run / "episodes.csv").read_text())
    return found


def test_table1_sweep_on_slurm_matches_the_local_run(cluster, tmp_path):
    local_s = sweep(tmp_path / "local")
    slurm_s = sweep(
        tmp_path / "slurm",
        "hydra/launcher=slurm",
        "hydra.launcher.cpus_per_task=1",
        "hydra.launcher.mem_gb=2",
        "hydra.launcher.timeout_min=10",
    )
    log.info("table1 sweep, %d jobs: local %.1f s, slurm %.1f s", len(POLICIES.split(",")), local_s, slurm_s)
    local, slurm = results(tmp_path / "local"), results(tmp_path / "slurm")
    assert sorted(local) == ["lm_sarl_circle5", "orca_circle5", "sg_hdrl_circle5"]
    assert slurm == local
    # Each job ran as a task of one SLURM array: submitit's log of task k names job <array id>_k.
    folder = tmp_path / "slurm" / "multirun" / ".submitit"
    tasks = sorted(p for p in folder.iterdir() if re.fullmatch(r"\d+_\d+", p.name))
    assert [p.name.split("_")[1] for p in tasks] == ["0", "1", "2"] and len({p.name.split("_")[0] for p in tasks}) == 1
    for task in tasks:
        text = "".join(p.read_text() for p in task.glob("*_log.*"))
        assert f"JobEnvironment(job_id={task.name}," in text and "Job completed successfully" in text
