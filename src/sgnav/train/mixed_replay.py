"""The low level's replay: the agent's own transitions beside a demonstration buffer that is never
overwritten, each batch drawing a fixed share of demonstrations (DQfD keeps its demonstrations for the
whole run; without them the +10 of the goal leaves the buffer with the last demonstration)."""

from __future__ import annotations

from pathlib import Path

import torch
from tensordict import TensorDictBase
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer


class MixedReplay:
    """Transitions with a ``demo`` flag [N] go to the demonstration buffer (``demo_size`` rows, 0: none),
    the others to the agent's (``size`` rows, FIFO). A batch of ``batch_size`` holds
    ``round(ratio * batch_size)`` demonstrations once both buffers have data, else it comes from the one
    that has."""

    def __init__(self, size: int, demo_size: int, batch_size: int, ratio: float) -> None:
        if not 0 <= ratio <= 1:
            raise ValueError(f"demonstration ratio must be in [0, 1], got {ratio}")
        self.batch_size, self.ratio = int(batch_size), float(ratio)
        self.agent = TensorDictReplayBuffer(storage=LazyTensorStorage(int(size)))
        self.demos = TensorDictReplayBuffer(storage=LazyTensorStorage(int(demo_size))) if demo_size else None

    def __len__(self) -> int:
        return len(self.agent) + self.num_demos

    @property
    def num_demos(self) -> int:
        return len(self.demos) if self.demos is not None else 0

    def extend(self, transitions: TensorDictBase) -> None:
        """Store transitions [N] by their ``demo`` flag."""
        demo = transitions["demo"].reshape(-1)
        if self.demos is not None and demo.any():
            self.demos.extend(transitions[demo])
            transitions = transitions[~demo]
        if transitions.shape[0]:
            self.agent.extend(transitions)

    def sample(self) -> TensorDictBase:
        """A batch [batch_size] (see the class docstring for its mix)."""
        if not self.num_demos:
            return self.agent.sample(self.batch_size)
        if not len(self.agent):
            return self.demos.sample(self.batch_size)
        k = round(self.ratio * self.batch_size)
        parts = [self.demos.sample(k)] if k else []
        if k < self.batch_size:
            parts.append(self.agent.sample(self.batch_size - k))
        return torch.cat(parts)

    def dumps(self, path: Path, *, demos: bool = True) -> None:
        """Write the agent's buffer to ``path/agent`` and (with ``demos``) the demonstrations to ``path/demos``."""
        Path(path).mkdir(parents=True, exist_ok=True)
        self.agent.dumps(Path(path) / "agent")
        if demos:
            self.dump_demos(Path(path) / "demos")

    def dump_demos(self, path: Path) -> None:
        if self.demos is not None and len(self.demos):
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            self.demos.dumps(Path(path))

    def loads(self, path: Path) -> None:
        """Read what :meth:`dumps` wrote (a missing part stays empty)."""
        if (Path(path) / "agent").is_dir():
            self.agent.loads(Path(path) / "agent")
        if (Path(path) / "demos").is_dir():
            self.load_demos(Path(path) / "demos")

    def load_demos(self, path: Path) -> None:
        if self.demos is None:
            raise ValueError(f"{path}: demonstrations found, but this run keeps none (policy.demo_frames)")
        self.demos.loads(Path(path))
