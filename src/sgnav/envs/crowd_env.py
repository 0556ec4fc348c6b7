"""CrowdNavEnv: CrowdNav's CrowdSim as a batched TorchRL environment."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from sgnav.sim.kinematics import action_velocities, closest_approach, preferred_velocity
from sgnav.sim.orca import orca_velocities
from sgnav.sim.rewards import Outcome, RewardConfig, outcome_and_reward
from sgnav.sim.scenarios import SCENARIOS, ScenarioConfig, check_num_humans, generate_scenes

ACTION_TYPES = ("discrete", "velocity")
STATE_DTYPE = torch.float64
"""Precision of the simulated state: CrowdSim keeps it in Python floats (float64)."""
ORCA_DTYPE = torch.float32
"""Precision of the humans' ORCA: RVO2 computes in float32 (and is matched bit for bit in it)."""


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA parameters of the humans (CrowdNav hard-codes these; lengths m, times s)."""

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    radius_margin: float = 0.01


@dataclass(frozen=True)
class CrowdNavConfig:
    """Everything that defines the simulated task; defaults are CrowdNav's env.config and paper Eq. 8."""

    time_step: float = 0.25
    time_limit: float = 25.0
    robot_v_pref: float = 1.0
    speed_samples: int = 5
    rotation_samples: int = 16
    scene: ScenarioConfig = field(default_factory=ScenarioConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    orca: OrcaConfig = field(default_factory=OrcaConfig)


class CrowdNavEnv(EnvBase):
    """A robot crossing a crowd of ORCA humans; ``num_envs`` independent episodes stepped together.

    Faithful to CrowdNav's CrowdSim: each human runs ORCA (RVO2 semantics) towards the antipode of its
    start, seeing the other humans and the robot only when ``robot_visible``; humans stay at their goal
    and keep taking part in ORCA. Collisions and ``d_min`` use the continuous closest approach over the
    step with the humans' velocities before the step. Checks: time-out (a step that starts at
    ``time_limit - 1`` s or later, CrowdNav's rule: at most 97 steps), collision, goal, discomfort.

    Episode i after ``set_seed(s)`` (or the ``seed`` argument) is scenario seed ``s + i``, handed out in
    reset order, so scenario seed k always yields the same scene whatever the batch size.

    The state is simulated in float64 as CrowdSim does with Python floats, the humans' ORCA in float32
    as RVO2 does; observations and rewards are given in ``dtype`` (float32 by default).

    Specs:
        robot_state [B, 8]: goal (2), v_pref, position (2), velocity (2), radius (m, m/s).
        human_states [B, N, 5]: position (2), velocity (2), radius.
        scenario_seed [B]: the scenario seed of the running episode.
        d_min [B, 1]: smallest surface distance robot-human during the last step (m; inf before one).
        outcome [B, 1]: 0 running, 1 success, 2 collision, 3 time-out (``sgnav.sim.rewards.Outcome``).
        action [B]: index into CrowdNav's 81 velocities, or with ``action_type="velocity"``
            a holonomic velocity [B, 2] (m/s), scaled down to ``robot_v_pref`` if faster.
        reward [B, 1], done / terminated (success, collision) / truncated (time-out) [B, 1].

    Examples:
        >>> env = CrowdNavEnv(num_envs=4, num_humans=5, seed=1000)
        >>> td = env.rollout(3)
        >>> td["next", "human_states"].shape
        torch.Size([4, 3, 5, 5])
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int,
        num_humans: int = 5,
        scenario: str = "circle_crossing",
        robot_visible: bool = False,
        seed: int = 0,
        device: str | torch.device = "cpu",
        *,
        action_type: str = "discrete",
        config: CrowdNavConfig | None = None,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        check_num_humans(num_humans)
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
        if action_type not in ACTION_TYPES:
            raise ValueError(f"unknown action_type {action_type!r}; expected one of {', '.join(ACTION_TYPES)}")
        super().__init__(device=device, batch_size=torch.Size([int(num_envs)]))
        self.cfg = config or CrowdNavConfig()
        self.num_envs, self.num_humans, self.scenario = int(num_envs), int(num_humans), scenario
        self.robot_visible, self.action_type, self.dtype = robot_visible, action_type, dtype
        self.actions = action_velocities(
            self.cfg.robot_v_pref, self.cfg.speed_samples, self.cfg.rotation_samples, dtype=STATE_DTYPE
        ).to(self.device)
        b, n, kw = self.num_envs, self.num_humans, {"device": self.device, "dtype": STATE_DTYPE}
        scene = self.cfg.scene
        self._robot_start = torch.tensor(scene.robot_start, **kw)
        self._robot_goal = torch.tensor(scene.robot_goal, **kw)
        self._robot_pos = torch.zeros(b, 2, **kw)
        self._robot_vel = torch.zeros(b, 2, **kw)
        self._human_pos = torch.zeros(b, n, 2, **kw)
        self._human_vel = torch.zeros(b, n, 2, **kw)
        self._human_goal = torch.zeros(b, n, 2, **kw)
        self._human_radius = torch.full((b, n), scene.human_radius, **kw)
        self._human_v_pref = torch.full((b, n), scene.human_v_pref, **kw)
        self._steps = torch.zeros(b, dtype=torch.long, device=self.device)
        self._scenario_seed = torch.zeros(b, dtype=torch.long, device=self.device)
        self._d_min = torch.full((b, 1), torch.inf, **kw)
        self._outcome = torch.zeros(b, 1, dtype=torch.long, device=self.device)
        self._block_start, self._block = 0, None
        self._make_specs()
        self._set_seed(seed)

    def _make_specs(self) -> None:
        b, n, kw = self.batch_size, self.num_humans, {"device": self.device}
        self.observation_spec = Composite(
            robot_state=Unbounded(shape=(*b, 8), dtype=self.dtype, **kw),
            human_states=Unbounded(shape=(*b, n, 5), dtype=self.dtype, **kw),
            scenario_seed=Unbounded(shape=b, dtype=torch.long, **kw),
            d_min=Unbounded(shape=(*b, 1), dtype=self.dtype, **kw),
            outcome=Categorical(len(Outcome), shape=(*b, 1), dtype=torch.long, **kw),
            shape=b,
        )
        if self.action_type == "discrete":
            self.action_spec = Categorical(self.actions.shape[0], shape=b, dtype=torch.long, **kw)
        else:
            v = self.cfg.robot_v_pref
            self.action_spec = Bounded(low=-v, high=v, shape=(*b, 2), dtype=self.dtype, **kw)
        self.reward_spec = Unbounded(shape=(*b, 1), dtype=self.dtype, **kw)
        self.full_done_spec = Composite(
            done=Categorical(2, shape=(*b, 1), dtype=torch.bool, **kw),
            terminated=Categorical(2, shape=(*b, 1), dtype=torch.bool, **kw),
            truncated=Categorical(2, shape=(*b, 1), dtype=torch.bool, **kw),
            shape=b,
        )

    def _set_seed(self, seed: int | None) -> None:
        """Episodes from now on use scenario seeds ``seed``, ``seed + 1``, ... in reset order."""
        seed = 0 if seed is None else int(seed)
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self._seed_offset, self._episodes_started = seed, 0
        self._block = None

    @property
    def next_scenario_seed(self) -> int:
        """The scenario seed the next reset row will get."""
        return self._seed_offset + self._episodes_started

    def _scenes(self, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Human starts and goals for consecutive seeds, generated ahead in blocks to amortise the cost."""
        lo, hi = int(seeds[0]), int(seeds[-1]) + 1
        if self._block is None or lo < self._block_start or hi > self._block_start + len(self._block.human_pos):
            count = max(hi - lo, self.num_envs, 64)
            self._block_start = lo
            self._block = generate_scenes(self.scenario, range(lo, lo + count), self.num_humans, self.cfg.scene)
        rows = seeds - self._block_start
        return self._block.human_pos[rows], self._block.human_goal[rows]

    def _observation(self) -> TensorDict:
        b = self.num_envs
        robot_state = torch.cat(
            (
                self._robot_goal.expand(b, 2),
                self._robot_pos.new_full((b, 1), self.cfg.robot_v_pref),
                self._robot_pos,
                self._robot_vel,
                self._robot_pos.new_full((b, 1), self.cfg.scene.robot_radius),
            ),
            dim=-1,
        )
        human_states = torch.cat((self._human_pos, self._human_vel, self._human_radius.unsqueeze(-1)), dim=-1)
        return TensorDict(
            robot_state=robot_state.to(self.dtype),
            human_states=human_states.to(self.dtype),
            scenario_seed=self._scenario_seed.clone(),
            d_min=self._d_min.to(self.dtype),
            outcome=self._outcome.clone(),
            batch_size=self.batch_size,
            device=self.device,
        )

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(self.num_envs)
        else:
            mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        rows = torch.nonzero(mask).squeeze(-1)
        count = rows.numel()
        if count:
            seeds = np.arange(count, dtype=np.int64) + self._seed_offset + self._episodes_started
            self._episodes_started += count
            pos, goal = self._scenes(seeds)
            kw = {"device": self.device, "dtype": STATE_DTYPE}
            self._human_pos[rows] = torch.as_tensor(pos, **kw)
            self._human_goal[rows] = torch.as_tensor(goal, **kw)
            self._human_vel[rows] = 0
            self._robot_pos[rows] = self._robot_start
            self._robot_vel[rows] = 0
            self._steps[rows] = 0
            self._scenario_seed[rows] = torch.as_tensor(seeds, device=self.device)
            self._d_min[rows] = torch.inf
            self._outcome[rows] = Outcome.RUNNING
        out = self._observation()
        out.update(self.full_done_spec.zero())
        return out

    def set_state(
        self,
        human_pos: torch.Tensor,
        human_vel: torch.Tensor,
        human_goal: torch.Tensor,
        robot_pos: torch.Tensor | None = None,
        robot_vel: torch.Tensor | None = None,
    ) -> TensorDictBase:
        """Overwrite the running episodes' state (humans [B, N, 2], robot [B, 2]; m, m/s).

        For hand-made scenes and for mirroring a real fleet; the episode clock and seeds are kept.
        Returns the new observation.
        """
        b, n = self.num_envs, self.num_humans
        given = {
            "human_pos": (human_pos, (b, n, 2)),
            "human_vel": (human_vel, (b, n, 2)),
            "human_goal": (human_goal, (b, n, 2)),
            "robot_pos": (robot_pos, (b, 2)),
            "robot_vel": (robot_vel, (b, 2)),
        }
        for name, (value, shape) in given.items():
            if value is None:
                continue
            if tuple(value.shape) != shape:
                raise ValueError(f"set_state: {name} must have shape {shape}, got {tuple(value.shape)}")
            setattr(self, f"_{name}", value.to(device=self.device, dtype=STATE_DTYPE).clone())
        return self._observation()

    def robot_velocity(self, action: torch.Tensor) -> torch.Tensor:
        """The robot's velocity [B, 2] (m/s) for an action of this env's action spec."""
        if self.action_type == "discrete":
            return self.actions[action.long()]
        vel = action.to(STATE_DTYPE)
        speed = torch.linalg.vector_norm(vel, dim=-1, keepdim=True)
        limit = self.cfg.robot_v_pref
        return torch.where(speed > limit, vel * (limit / speed.clamp_min(1e-12)), vel)

    def human_velocities(self) -> torch.Tensor:
        """The humans' ORCA velocities [B, N, 2] (m/s) for the current state."""
        cfg, orca = self.cfg, self.cfg.orca
        pos, vel = self._human_pos, self._human_vel
        radius = self._human_radius + orca.radius_margin
        pref = preferred_velocity(pos, self._human_goal)
        speed = self._human_v_pref
        if self.robot_visible:
            # The robot joins as one more agent; its own ORCA row is computed and discarded.
            b = self.num_envs
            pos = torch.cat((pos, self._robot_pos.unsqueeze(1)), 1)
            vel = torch.cat((vel, self._robot_vel.unsqueeze(1)), 1)
            radius = torch.cat((radius, radius.new_full((b, 1), cfg.scene.robot_radius + orca.radius_margin)), 1)
            pref = torch.cat((pref, pref.new_zeros(b, 1, 2)), 1)
            speed = torch.cat((speed, speed.new_full((b, 1), cfg.robot_v_pref)), 1)
        f32 = (t.to(ORCA_DTYPE) for t in (pos, vel, radius, pref, speed))
        new_vel = orca_velocities(
            *f32,
            time_step=cfg.time_step,
            time_horizon=orca.time_horizon,
            neighbor_dist=orca.neighbor_dist,
            max_neighbors=orca.max_neighbors,
        )
        return new_vel[:, : self.num_humans].to(STATE_DTYPE)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        cfg, dt = self.cfg, self.cfg.time_step
        robot_vel = self.robot_velocity(tensordict["action"])
        human_vel = self.human_velocities()

        rel_pos = self._human_pos - self._robot_pos.unsqueeze(1)
        rel_vel = self._human_vel - robot_vel.unsqueeze(1)
        surface = closest_approach(rel_pos, rel_vel, dt) - self._human_radius - cfg.scene.robot_radius
        d_min = surface.amin(-1) if self.num_humans else surface.new_full((self.num_envs,), torch.inf)
        collision = d_min < 0
        end = self._robot_pos + robot_vel * dt
        reached = torch.linalg.vector_norm(end - self._robot_goal, dim=-1) < cfg.scene.robot_radius
        timeout = self._steps * dt >= cfg.time_limit - 1
        outcome, reward = outcome_and_reward(timeout, collision, reached, d_min, dt, cfg.reward)

        self._robot_pos = end
        self._robot_vel = robot_vel
        self._human_pos = self._human_pos + human_vel * dt
        self._human_vel = human_vel
        self._steps = self._steps + 1
        self._d_min = d_min.unsqueeze(-1)
        self._outcome = outcome.unsqueeze(-1)

        out = self._observation()
        terminated = ((outcome == Outcome.SUCCESS) | (outcome == Outcome.COLLISION)).unsqueeze(-1)
        truncated = (outcome == Outcome.TIMEOUT).unsqueeze(-1)
        out.set("reward", reward.unsqueeze(-1).to(self.dtype))
        out.set("terminated", terminated)
        out.set("truncated", truncated)
        out.set("done", terminated | truncated)
        return out
