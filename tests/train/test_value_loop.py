"""LM-SARL / SARL training: the TD update by hand, and smoke runs of the real CLI (imitation, TD, resume)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict
from torch import nn

from sgnav.checkpoint import load_checkpoint
from sgnav.runlog import read_rows
from sgnav.train.value_loop import td_update

TINY = [
    "train.num_envs=4",
    "train.steps_per_batch=4",
    "train.batch_size=16",
    "train.value.val_episodes=2",
    "train.progress=false",
    "train.threads=1",
    "train.imitation.episodes=6",
    "train.imitation.epochs=2",
    "train.value.updates_per_batch=1",
    "train.value.val_interval_frames=32",
    "train.value.target_update_frames=32",
]


def run(module, *args):
    proc = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


class Constant(nn.Module):
    def __init__(self, c: float) -> None:
        super().__init__()
        self.c = nn.Parameter(torch.tensor(c))

    def forward(self, robot_state, human_states, human_mask):
        return self.c.expand(robot_state.shape[0], 1)


def test_td_update_regresses_on_reward_plus_discounted_target_value():
    value, target = Constant(1.0), Constant(2.0)
    batch = TensorDict(
        robot_state=torch.zeros(2, 8),
        human_states=torch.zeros(2, 1, 5),
        human_mask=torch.ones(2, 1, dtype=torch.bool),
        next=TensorDict(
            robot_state=torch.zeros(2, 8),
            human_states=torch.zeros(2, 1, 5),
            human_mask=torch.ones(2, 1, dtype=torch.bool),
            reward=torch.tensor([[0.5], [-0.25]]),
            terminated=torch.tensor([[False], [True]]),
            batch_size=[2],
        ),
        batch_size=[2],
    )
    opt = torch.optim.SGD(value.parameters(), lr=0.1)
    loss = td_update(value, target, opt, batch, discount=0.9, grad_clip=100.0)
    y = torch.tensor([0.5 + 0.9 * 2.0, -0.25])  # the collision ends the episode: no bootstrap
    assert loss == pytest.approx(((1.0 - y) ** 2).mean().item())
    assert value.c.item() == pytest.approx(1.0 - 0.1 * (2 * (1.0 - y)).mean().item())
    assert target.c.item() == 2.0


@pytest.mark.parametrize("policy", ["lm_sarl", "sarl"])
def test_train_imitation_then_td_writes_a_checkpoint_that_eval_loads(tmp_path, policy):
    out = tmp_path / policy
    run("sgnav.train", f"policy={policy}", f"train.out={out}", "train.value.total_frames=64", *TINY)
    rows = read_rows(out / "log.csv.gz")
    imitation = [r for r in rows if r["imitation_epoch"]]
    assert [int(r["imitation_epoch"]) for r in imitation] == [1, 2] and all(
        float(r["loss_imitation"]) > 0 for r in imitation
    )
    td_rows = [r for r in rows if not r["imitation_epoch"]]
    assert [int(r["frames"]) for r in td_rows] == [16, 32, 48, 64]
    assert [r["val_success"] != "" for r in td_rows] == [False, True, False, True]
    ckpt = load_checkpoint(out / "last.pt", expected_policy=policy)
    counters = ckpt.state["counters"]
    assert counters["frames"] == 64 and counters["updates"] == 4 and counters["imitation_states"] > 0
    assert counters["next_train_seed"] >= 2000 + 6 + 4  # after the demonstrations, one per env at least
    run(
        "sgnav.eval",
        f"policy={policy}",
        f"checkpoint={out / 'best.pt'}",
        "eval.episodes=3",
        f"eval.out={tmp_path / 'eval'}",
        "eval.progress=false",
    )
    assert json.loads((tmp_path / "eval" / "metrics.json").read_text())["episodes"] == 3


def test_sarl_trains_reading_the_obstacle_points_and_its_checkpoint_needs_them(tmp_path):
    out, nodes = tmp_path / "run", ["env=corridor", "env.obstacle_points=4", "policy.obstacle_nodes=true"]
    run("sgnav.train", "policy=sarl", *nodes, f"train.out={out}", "train.value.total_frames=32", *TINY)
    ckpt = load_checkpoint(out / "last.pt", expected_policy="sarl")
    assert ckpt.state["counters"]["imitation_states"] > 0 and ckpt.config.policy.obstacle_nodes
    evaluated = tmp_path / "eval"
    args = ["policy=sarl", f"checkpoint={out / 'best.pt'}", "eval.episodes=2", "eval.progress=false"]
    run("sgnav.eval", *args, *nodes, f"eval.out={evaluated}")
    assert json.loads((evaluated / "metrics.json").read_text())["sees_obstacles"]
    proc = subprocess.run(
        [sys.executable, "-m", "sgnav.eval", *args, "env=corridor", f"eval.out={tmp_path / 'x'}"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode != 0 and "obstacle_nodes" in proc.stderr


def test_resume_skips_imitation_and_continues_counters(tmp_path):
    out = tmp_path / "run"
    base = ["policy=sarl", f"train.out={out}", "train.value.eps_fraction=1.0", *TINY, "train.save_buffers=true"]
    run("sgnav.train", *base, "train.value.total_frames=32")
    first = load_checkpoint(out / "last.pt")
    assert (out / "last.buffers").is_dir()
    run("sgnav.train", *base, "train.value.total_frames=64", f"train.resume={out / 'last.pt'}")
    rows = read_rows(out / "log.csv.gz")
    assert sum(1 for r in rows if r["imitation_epoch"]) == 2  # only the first run pretrained
    assert [int(r["frames"]) for r in rows if not r["imitation_epoch"]] == [16, 32, 48, 64]
    at_48 = next(r for r in rows if r["frames"] == "48")
    assert float(at_48["epsilon"]) == pytest.approx(0.5 + (48 / 64) * (0.1 - 0.5), rel=1e-5)  # 6 digits in the log
    second = load_checkpoint(out / "last.pt")
    assert second.state["counters"]["next_train_seed"] > first.state["counters"]["next_train_seed"]
    assert second.state["counters"]["imitation_states"] == first.state["counters"]["imitation_states"]


def test_train_refuses_a_checkpoint_of_another_policy(tmp_path):
    out = tmp_path / "run"
    run("sgnav.train", "policy=sarl", f"train.out={out}", "train.value.total_frames=16", *TINY)
    proc = subprocess.run(
        [sys.executable, "-m", "sgnav.train", "policy=lm_sarl", f"train.resume={out / 'last.pt'}", *TINY],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode != 0 and "checkpoint is for policy 'sarl'" in proc.stderr
