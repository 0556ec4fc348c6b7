"""Faults in long runs: training killed with SIGKILL at random points resumes with consistent counters, a
log without gaps or repeats, and loadable best/last checkpoints."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time

import numpy as np

from sgnav.checkpoint import load_checkpoint
from sgnav.runlog import read_rows

KILLS = 10
BATCH = 16  # 4 envs x 4 steps
VAL = 160
TINY = [
    "policy=sg_hdrl_l",
    "train.num_envs=4",
    "train.steps_per_batch=4",
    "train.warmup_frames=32",
    "train.batch_size=16",
    f"train.val_interval_frames={VAL}",
    "train.val_episodes=2",
    "train.progress=false",
    "train.updates_per_batch=1",
    "train.threads=1",
    "train.total_frames=1000000",
]


def log_frames(out) -> list[int]:
    return [int(r["frames"]) for r in read_rows(out / "log.csv.gz") if (r["frames"] or "").isdigit()]


def check_run(out) -> int:
    """The invariants a killed run must keep; returns the frames of last.pt (0 when none yet)."""
    if not (out / "last.pt").exists():
        assert not (out / "best.pt").exists()
        return 0
    last = load_checkpoint(out / "last.pt", expected_policy="sg_hdrl_l").state["counters"]
    assert last["frames"] % VAL == 0 and 0 < last["best_frames"] <= last["frames"]
    assert [v[0] for v in last["validations"]] == list(range(VAL, last["frames"] + 1, VAL))
    best = load_checkpoint(out / "best.pt").state["counters"] if (out / "best.pt").exists() else None
    if best is None or best["frames"] != last["best_frames"]:
        # Killed between writing last.pt and updating best.pt: the resumed run copies the rule's pick from
        # last.pt itself or from candidates/.
        kept = out / "candidates" / f"frames_{last['best_frames']:09d}.pt"
        assert last["best_frames"] == last["frames"] or kept.is_file()
    else:
        assert best["best_frames"] == best["frames"]
        np.testing.assert_equal(best["validations"], last["validations"][: len(best["validations"])])  # NaN == NaN
    assert last["updates"] == (last["frames"] - 32) // BATCH + 1  # one update a batch from the warm-up on
    frames = log_frames(out)
    assert frames[: last["frames"] // BATCH] == list(range(BATCH, last["frames"] + 1, BATCH))
    return last["frames"]


def wait_until(done, proc: subprocess.Popen, what: str, timeout: float) -> None:
    """Poll ``done()`` until it holds; fail with the run's stderr if the run ends or ``timeout`` (s) passes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if done():
            return
        time.sleep(0.05)
    raise AssertionError(f"the run {what}: {proc.stderr.read()[-3000:]}")


def wait_for_training(out, resumed: int, proc: subprocess.Popen) -> None:
    """Until the run logs a batch beyond the frames it resumed from."""

    def logged() -> bool:
        return (out / "log.csv.gz").exists() and max(log_frames(out), default=0) > resumed

    wait_until(logged, proc, "did not start training", 120)


def wait_for_checkpoint(out, resumed: int, proc: subprocess.Popen) -> None:
    """Until last.pt holds more frames than the run resumed from: on a slow machine, runs killed at
    random within a few seconds might otherwise never get that far."""

    def saved() -> bool:
        return (out / "last.pt").exists() and load_checkpoint(out / "last.pt").state["counters"]["frames"] > resumed

    wait_until(saved, proc, "wrote no checkpoint", 300)


def test_sigkill_at_random_points_resumes_consistently(tmp_path):
    rng = random.Random(0)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "sgnav.train", f"train.out={out}", *TINY]
    progress = []
    for trial in range(KILLS):
        resumed = check_run(out)
        resume = [f"train.resume={out / 'last.pt'}"] if resumed else []
        proc = subprocess.Popen([*cmd, *resume], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if trial % 3 == 0:
            time.sleep(rng.uniform(0.2, 3.0))  # during start-up (or a resume's first steps)
        elif trial % 3 == 2:
            wait_for_checkpoint(out, resumed, proc)
            time.sleep(rng.uniform(0.0, 1.0))  # just after a checkpoint, or in the next one's write
        else:
            wait_for_training(out, resumed, proc)
            time.sleep(rng.uniform(0.0, 2.5))  # collection, an update, a validation or a checkpoint write
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
        progress.append(check_run(out))
    assert progress == sorted(progress) and progress[-1] > 0, progress
    # The resumed run finishes its (now short) schedule: the log is every batch once, the counters agree.
    done = load_checkpoint(out / "last.pt").state["counters"]["frames"] + 2 * VAL
    subprocess.run(
        [*cmd, f"train.resume={out / 'last.pt'}", f"train.total_frames={done}"], check=True, capture_output=True
    )
    assert check_run(out) == done
    assert log_frames(out) == list(range(BATCH, done + 1, BATCH))
