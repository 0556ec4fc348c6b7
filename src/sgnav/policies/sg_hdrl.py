"""SG-HDRL (high level picks a subgoal every c steps, low level one of 81 actions every step) and its
low-level-only ablation SG-HDRL-L (the paper's RN-ST-GANet), as TensorDict modules."""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import DictConfig
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import Tensor, nn
from torchrl.data import Categorical
from torchrl.envs import Transform
from torchrl.modules import EGreedyModule, QValueModule

from sgnav.checkpoint import load_checkpoint
from sgnav.envs.transforms import ObstacleNodes, OptionClock, held_subgoal, human_history
from sgnav.models import STGANetQ
from sgnav.policies.registry import register_policy
from sgnav.sim.config import CrowdNavConfig, check_kinematics
from sgnav.sim.kinematics import subgoal_offsets

NUM_ACTIONS = 81
OBS_KEYS = ["robot_state", "human_history", "human_history_mask"]


class HoldSubgoal(nn.Module):
    """The subgoal in force (see ``sgnav.envs.transforms.held_subgoal``) and the low level's input s_sg."""

    def __init__(self, subgoal_distance: float) -> None:
        super().__init__()
        self.register_buffer("offsets", subgoal_offsets(subgoal_distance))

    def forward(
        self, robot_state: Tensor, subgoal: Tensor, option_step: Tensor, subgoal_prev: Tensor, subgoal_prev_pos: Tensor
    ) -> tuple[Tensor, Tensor, Tensor]:
        """-> subgoal index [B], subgoal position [B, 2] (m), offset p_sg - p [B, 2] (m)."""
        index, pos = held_subgoal(robot_state, subgoal, option_step, subgoal_prev, subgoal_prev_pos, self.offsets)
        return index, pos, pos - robot_state[..., 3:5]


@dataclass
class SGHDRLModules:
    """The networks of one SG-HDRL agent. ``high_value``/``low_value`` are what the DQN losses train;
    ``policy(explore=...)`` assembles the acting policy."""

    low_value: TensorDictSequential
    high_value: TensorDictSequential | None
    hold: TensorDictModule | None
    low_greedy: EGreedyModule
    high_greedy: EGreedyModule | None

    def policy(self, explore: bool) -> TensorDictSequential:
        """The acting policy; with ``explore`` the epsilon-greedy modules are included."""
        parts = []
        if self.high_value is not None:
            parts += [self.high_value, *([self.high_greedy] if explore else []), self.hold]
        parts += [self.low_value, *([self.low_greedy] if explore else [])]
        return TensorDictSequential(*parts)

    def nets(self) -> dict[str, nn.Module]:
        """The trainable networks by name (for checkpoints)."""
        out = {"low": self.low_value}
        if self.high_value is not None:
            out["high"] = self.high_value
        return out


def hierarchical(policy_cfg: DictConfig) -> bool:
    return policy_cfg.name == "sg_hdrl"


def build_modules(policy_cfg: DictConfig, heading: bool = False) -> SGHDRLModules:
    """Fresh networks for ``sg_hdrl`` or ``sg_hdrl_l`` as configured in the ``policy`` group; ``heading``:
    the robot has one (a unicycle or a differential drive), and the networks read it."""
    net = {
        "history": int(policy_cfg.history),
        "embed_dim": int(policy_cfg.embed_dim),
        "hidden_dim": int(policy_cfg.hidden_dim),
        "head_sizes": tuple(int(s) for s in policy_cfg.head_sizes),
        "heading": heading,
    }
    low_spec = Categorical(NUM_ACTIONS)
    high = hold = high_greedy = None
    if hierarchical(policy_cfg):
        num_subgoals = subgoal_offsets().shape[0]
        high_spec = Categorical(num_subgoals)
        high = TensorDictSequential(
            TensorDictModule(STGANetQ(num_subgoals, **net), in_keys=OBS_KEYS, out_keys=["subgoal_value"]),
            QValueModule(
                action_space="categorical",
                action_value_key="subgoal_value",
                spec=high_spec,
                out_keys=["subgoal", "subgoal_value", "chosen_subgoal_value"],
            ),
        )
        high_greedy = EGreedyModule(high_spec, eps_init=1.0, eps_end=0.1, annealing_num_steps=1, action_key="subgoal")
        hold = TensorDictModule(
            HoldSubgoal(float(policy_cfg.subgoal_distance)),
            in_keys=["robot_state", "subgoal", "option_step", "subgoal_prev", "subgoal_prev_pos"],
            out_keys=["subgoal", "subgoal_pos", "subgoal_offset"],
        )
        low_net = TensorDictModule(
            STGANetQ(NUM_ACTIONS, extra_dim=2, **net), in_keys=[*OBS_KEYS, "subgoal_offset"], out_keys=["action_value"]
        )
    else:
        low_net = TensorDictModule(STGANetQ(NUM_ACTIONS, **net), in_keys=OBS_KEYS, out_keys=["action_value"])
    low = TensorDictSequential(low_net, QValueModule(action_space="categorical", spec=low_spec))
    low_greedy = EGreedyModule(low_spec, eps_init=1.0, eps_end=0.1, annealing_num_steps=1)
    return SGHDRLModules(low, high, hold, low_greedy, high_greedy)


def env_transforms(policy_cfg: DictConfig) -> list[Transform]:
    """The env transforms these policies read: with ``obstacle_nodes`` the obstacle points as static humans,
    the human history and, for SG-HDRL, the subgoal clock."""
    out: list[Transform] = [ObstacleNodes()] if policy_cfg.get("obstacle_nodes") else []
    out.append(human_history(int(policy_cfg.history)))
    if hierarchical(policy_cfg):
        out.append(OptionClock(int(policy_cfg.option_period), float(policy_cfg.subgoal_distance)))
    return out


def _build_from_checkpoint(name: str, policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None):
    if checkpoint is None:
        raise ValueError(f"policy {name!r} is learned: pass checkpoint=PATH")
    ckpt = load_checkpoint(checkpoint, expected_policy=name)
    ckpt.check_obstacle_nodes(policy_cfg)
    drive = check_kinematics(ckpt.config.env, env_cfg, checkpoint)
    modules = build_modules(ckpt.config.policy, heading=drive.has_heading)
    ckpt.load_nets(modules.nets())
    return modules.policy(explore=False)


@register_policy("sg_hdrl", action_type="discrete", transforms=env_transforms, needs_checkpoint=True)
def build_sg_hdrl(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictSequential:
    """Greedy SG-HDRL from a checkpoint."""
    return _build_from_checkpoint("sg_hdrl", policy_cfg, env_cfg, checkpoint)


@register_policy("sg_hdrl_l", action_type="discrete", transforms=env_transforms, needs_checkpoint=True)
def build_sg_hdrl_l(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictSequential:
    """Greedy SG-HDRL-L (low level alone) from a checkpoint."""
    return _build_from_checkpoint("sg_hdrl_l", policy_cfg, env_cfg, checkpoint)
