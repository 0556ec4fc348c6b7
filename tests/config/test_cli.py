"""The CLIs refuse a bad config before anything runs: exit code 2, one message naming the key, the value
and what is allowed, and nothing written (no output folder, no Hydra folder, no sweep folder)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .cases import REPORTED


def run(cwd, module: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    "override, expected",
    [
        *REPORTED,
        ("env.robot_vpref=-1", "env.robot_vpref: unknown key; did you mean 'env.robot_v_pref'?"),
    ],
)
def test_eval_refuses_and_writes_nothing(tmp_path, override, expected):
    proc = run(tmp_path, "sgnav.eval", "policy=orca", override, "eval.out=results")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("sgnav: invalid config (1 problem):") and expected in proc.stderr
    assert "Traceback" not in proc.stderr and not any(tmp_path.iterdir())


def test_train_refuses_before_hydra_makes_its_run_folder(tmp_path):
    proc = run(tmp_path, "sgnav.train", "policy=sg_hdrl_l", "train.lr=-1", "train.eps_end=1.5", "+train.tua=0.1")
    assert proc.returncode == 2, proc.stderr
    for line in (
        "train.tua: unknown key; did you mean 'train.tau'?",
        "train.lr = -1: must be > 0",
        "train.eps_end = 1.5: must be >= 0 and <= 1",
    ):
        assert line in proc.stderr
    assert not any(tmp_path.iterdir())


def test_a_sweep_with_one_bad_job_launches_none(tmp_path):
    proc = run(tmp_path, "sgnav.train", "-m", "policy=sg_hdrl_l", "env.time_step=0.25,-0.25", "seed=0,1")
    assert proc.returncode == 2, proc.stderr
    assert "invalid config (1 problem):\n  env.time_step = -0.25: must be > 0 (s)" in proc.stderr
    assert not any(tmp_path.iterdir())


def test_an_unwritable_output_folder_is_refused(tmp_path):
    (tmp_path / "blocker").write_text("")
    proc = run(tmp_path, "sgnav.eval", "policy=orca", "eval.out=blocker/out")
    assert proc.returncode == 2 and "eval.out = 'blocker/out': cannot be created:" in proc.stderr
    proc = run(tmp_path, "sgnav.train", "policy=sg_hdrl_l", "hydra.run.dir=blocker/run")
    assert proc.returncode == 2 and "hydra.run.dir = 'blocker/run': cannot be created:" in proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["blocker"]
