"""Environment transforms: the obstacle points as static humans, what the robot last saw of each human,
the T+1-frame history of the humans, the LiDAR's stacked scans,
the subgoal clock of SG-HDRL, and the humans' true next states for CrowdNav's query_env lookahead."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch import Tensor
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import CatFrames, Compose, Transform, UnsqueezeTransform

from sgnav.sim.kinematics import subgoal_offsets, subgoal_position


class ObstacleNodes(Transform):
    """Appends the K obstacle points the robot observes (``obstacle_points`` [B, K, 3]) to the humans, so a
    network that reads humans only reads the walls too: each point becomes a static human of radius 0
    (position, velocity 0, radius 0) in ``human_states`` [B, N + K, 5], seen where the point is real
    (``human_mask`` [B, N + K]), and in ``human_next_states`` where that key is present (a point stays put).

    A robot of radius r touches a point at distance r, as it touches a human of radius R at r + R, so the
    networks' features (offset, velocity, radius, distance, radius sum) keep their meaning. The humans
    alone stay in ``human_states_true`` [B, N, 5] (set here where no sensor set it), which the metrics and
    figures read. Put it after :class:`NextHumanStates` and before every transform that reads the humans.
    """

    MISSING = "ObstacleNodes needs the env's obstacle points: set env.obstacle_points > 0"

    def __init__(self) -> None:
        super().__init__(in_keys=["obstacle_points"], out_keys=["human_states", "human_mask"])

    def _nodes(self, out: TensorDictBase) -> TensorDictBase:
        if "obstacle_points" not in out.keys():
            raise ValueError(self.MISSING)
        points, humans = out["obstacle_points"], out["human_states"]
        # (x, y, then velocity 0 and radius 0)
        nodes = torch.cat((points[..., :2], points.new_zeros(*points.shape[:-1], 3)), -1).to(humans.dtype)
        if "human_states_true" not in out.keys():
            out.set("human_states_true", humans)
        out.set("human_states", torch.cat((humans, nodes), -2))
        out.set("human_mask", torch.cat((out["human_mask"], points[..., 2] > 0), -1))
        if "human_next_states" in out.keys():
            out.set("human_next_states", torch.cat((out["human_next_states"], nodes), -2))
        return out

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._nodes(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._nodes(next_tensordict)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        if "obstacle_points" not in observation_spec.keys():
            raise ValueError(self.MISSING)
        k = observation_spec["obstacle_points"].shape[-2]
        humans = observation_spec["human_states"]
        if "human_states_true" not in observation_spec.keys():
            observation_spec["human_states_true"] = humans.clone()
        b, n, dev = humans.shape[:-2], humans.shape[-2], humans.device
        for key in ("human_states", "human_next_states"):
            if key in observation_spec.keys():
                observation_spec[key] = Unbounded(shape=(*b, n + k, 5), dtype=humans.dtype, device=dev)
        observation_spec["human_mask"] = Categorical(2, shape=(*b, n + k), dtype=torch.bool, device=dev)
        return observation_spec


class LastSeen(Transform):
    """What the robot last saw of each human: ``human_last_seen`` [B, N, 5] (the human's state when last
    seen, as ``human_states`` then reported it; zeros before it ever was), ``human_known`` [B, N] (seen at
    least once this episode) and ``human_age`` [B, N] (steps since it was last seen: 0 while in view, inf
    before it ever was). With a sensor that sees everyone these are ``human_states``, True and 0.
    """

    def __init__(self) -> None:
        super().__init__(
            in_keys=["human_states", "human_mask"], out_keys=["human_last_seen", "human_known", "human_age"]
        )

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        humans, mask = tensordict_reset["human_states"], tensordict_reset["human_mask"]
        tensordict_reset.set("human_last_seen", humans.clone())
        tensordict_reset.set("human_known", mask.clone())
        age = torch.where(mask, 0.0, torch.inf).to(humans.dtype)
        tensordict_reset.set("human_age", age)
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        humans, mask = next_tensordict["human_states"], next_tensordict["human_mask"]
        last = torch.where(mask.unsqueeze(-1), humans, tensordict["human_last_seen"])
        next_tensordict.set("human_last_seen", last)
        next_tensordict.set("human_known", tensordict["human_known"] | mask)
        next_tensordict.set("human_age", torch.where(mask, 0.0, tensordict["human_age"] + 1))
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        humans = observation_spec["human_states"]
        observation_spec["human_last_seen"] = humans.clone()
        observation_spec["human_known"] = observation_spec["human_mask"].clone()
        observation_spec["human_age"] = Unbounded(shape=humans.shape[:-1], dtype=humans.dtype, device=humans.device)
        return observation_spec


def human_history(history: int = 3, out_key: str = "human_history") -> Compose:
    """Transforms adding ``out_key`` [B, history + 1, N, 5]: frames t-history .. t, oldest first, of what
    the robot last saw of each human (:class:`LastSeen`, whose keys come too), and ``<out_key>_mask``
    [B, history + 1, N]: whether the human had been seen by that frame.

    After a reset the first frame is repeated (CatFrames' ``padding="same"``), per environment.
    """
    if isinstance(history, bool) or not isinstance(history, int) or history < 0:
        raise ValueError(f"history must be a non-negative integer, got {history!r}")
    mask_key = f"{out_key}_mask"
    return Compose(
        LastSeen(),
        UnsqueezeTransform(-3, in_keys=["human_last_seen"], out_keys=[out_key]),
        UnsqueezeTransform(-2, in_keys=["human_known"], out_keys=[mask_key]),
        CatFrames(N=history + 1, dim=-3, in_keys=[out_key], out_keys=[out_key]),
        CatFrames(N=history + 1, dim=-2, in_keys=[mask_key], out_keys=[mask_key]),
    )


def lidar_history(frames: int = 5, out_key: str = "lidar_history") -> Compose:
    """Transforms adding ``out_key`` [B, frames, beams]: the last ``frames`` LiDAR scans (key ``lidar``),
    oldest first (social-jym's LaserNav stacks 5). After a reset the first scan is repeated, per environment.
    """
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ValueError(f"frames must be a positive integer, got {frames!r}")
    return Compose(
        UnsqueezeTransform(-2, in_keys=["lidar"], out_keys=[out_key]),
        CatFrames(N=frames, dim=-2, in_keys=[out_key], out_keys=[out_key]),
    )


def held_subgoal(
    robot_state: Tensor,
    subgoal: Tensor,
    option_step: Tensor,
    subgoal_prev: Tensor,
    subgoal_prev_pos: Tensor,
    offsets: Tensor,
) -> tuple[Tensor, Tensor]:
    """The subgoal in force at this step: (index [B], world position [B, 2] (m)).

    On a decision step (``option_step`` [B, 1] == 0) it is the high-level action ``subgoal`` placed from
    the current ``robot_state``; otherwise the one held from the previous step (``subgoal_prev``,
    ``subgoal_prev_pos``). The policy and :class:`OptionClock` both use this, so they agree.
    """
    decide = option_step.squeeze(-1) == 0
    index = torch.where(decide, subgoal, subgoal_prev)
    pos = torch.where(decide.unsqueeze(-1), subgoal_position(robot_state, subgoal, offsets), subgoal_prev_pos)
    return index, pos


class OptionClock(Transform):
    """Keeps SG-HDRL's option state in the env: the option step and the subgoal held between decisions.

    Adds the action ``subgoal`` (one of the 6 high-level actions, read on decision steps only) and the
    observations ``option_step`` [B, 1] (0 = the high level decides now; every ``period`` steps, and
    at every reset), ``subgoal_prev`` / ``subgoal_prev_pos`` (the subgoal held during the last step)
    and ``intrinsic_reward`` [B, 1] = clip(-||p' - p_sg||, -2, 0), the paper's R_I for that step
    (p' the robot position after the step, p_sg the subgoal held during it; 0 at reset).

    Args:
        period: c, steps between high-level decisions (paper: 2).
        subgoal_distance: radius of the subgoal ring (m, paper: 2).
    """

    def __init__(self, period: int = 2, subgoal_distance: float = 2.0) -> None:
        if isinstance(period, bool) or not isinstance(period, int) or period < 1:
            raise ValueError(f"period must be a positive integer, got {period!r}")
        super().__init__(in_keys=[], out_keys=[])
        self.period = period
        self.register_buffer("offsets", subgoal_offsets(subgoal_distance))

    @property
    def num_subgoals(self) -> int:
        return self.offsets.shape[0]

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        b = tensordict_reset.batch_size
        pos = tensordict_reset["robot_state"][..., 3:5]
        tensordict_reset.set("option_step", torch.zeros(*b, 1, dtype=torch.long, device=pos.device))
        tensordict_reset.set("subgoal_prev", torch.full(b, self.num_subgoals - 1, dtype=torch.long, device=pos.device))
        tensordict_reset.set("subgoal_prev_pos", pos.clone())
        tensordict_reset.set("intrinsic_reward", torch.zeros(*b, 1, dtype=pos.dtype, device=pos.device))
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        index, pos = held_subgoal(
            *(tensordict[k] for k in ("robot_state", "subgoal", "option_step", "subgoal_prev", "subgoal_prev_pos")),
            self.offsets,
        )
        next_tensordict.set("option_step", (tensordict["option_step"] + 1) % self.period)
        next_tensordict.set("subgoal_prev", index)
        next_tensordict.set("subgoal_prev_pos", pos)
        dist = torch.linalg.vector_norm(next_tensordict["robot_state"][..., 3:5] - pos, dim=-1, keepdim=True)
        next_tensordict.set("intrinsic_reward", torch.clamp(-dist, -2.0, 0.0))
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        b, dev = observation_spec.shape, observation_spec.device
        dtype = observation_spec["robot_state"].dtype
        observation_spec["option_step"] = Bounded(0, self.period - 1, shape=(*b, 1), dtype=torch.long, device=dev)
        observation_spec["subgoal_prev"] = Categorical(self.num_subgoals, shape=b, dtype=torch.long, device=dev)
        observation_spec["subgoal_prev_pos"] = Unbounded(shape=(*b, 2), dtype=dtype, device=dev)
        observation_spec["intrinsic_reward"] = Unbounded(shape=(*b, 1), dtype=dtype, device=dev)
        return observation_spec

    def transform_action_spec(self, action_spec: Composite) -> Composite:
        action_spec["subgoal"] = Categorical(
            self.num_subgoals, shape=action_spec.shape, dtype=torch.long, device=action_spec.device
        )
        return action_spec


class NextHumanStates(Transform):
    """Adds ``human_next_states`` [B, N, 5]: the humans after the coming step, from the simulator itself.

    CrowdNav's ``query_env`` lookahead: the humans' ORCA velocities for the current state, applied for
    one step (positions + v dt, velocities v). With an invisible robot they do not depend on the robot's
    action; a visible robot is refused, since the humans' reaction would differ per action.
    """

    def __init__(self) -> None:
        super().__init__(in_keys=[], out_keys=["human_next_states"])

    def _next_humans(self, out: TensorDictBase) -> TensorDictBase:
        base = self.parent.base_env
        if base.robot_visible:
            raise ValueError("NextHumanStates (query_env) needs an invisible robot: humans react to a visible one")
        humans = out["human_states"]
        vel = base.human_velocities().to(humans.dtype)
        pos = humans[..., 0:2] + vel * base.cfg.time_step
        out.set("human_next_states", torch.cat((pos, vel, humans[..., 4:5]), -1))
        return out

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._next_humans(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._next_humans(next_tensordict)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec["human_next_states"] = observation_spec["human_states"].clone()
        return observation_spec
