"""CrowdNavEnv: CrowdNav's CrowdSim as a batched TorchRL environment."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase, is_tensor_collection
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import NUMPY_DTYPES, STATE_DTYPE, CrowdSim
from sgnav.sim.drive import clip_command, command_bounds, track
from sgnav.sim.obstacle_points import nearest_edge_points
from sgnav.sim.rewards import Outcome

ACTION_TYPES = ("discrete", "continuous", "velocity")
"""``discrete``: an index into the kinematics' 81 commands; ``continuous``: the kinematics' command itself
(a bounded box, ``sgnav.sim.drive``); ``velocity``: a desired world velocity, which a holonomic robot
takes as its command and the other kinematics follow with ``sgnav.sim.drive.track``'s heading controller."""


class CrowdNavEnv(EnvBase):
    """A robot crossing a crowd of ORCA humans; ``num_envs`` independent episodes stepped together.

    The TorchRL view of :class:`sgnav.sim.crowd_sim.CrowdSim` (CrowdNav's CrowdSim: ORCA humans that see
    the robot only when ``robot_visible``, continuous collision checks, CrowdNav's check order and its
    time-out rule, at most 97 steps). ``backend`` picks the simulator's implementation: None (the
    compiled CPU step on CPU, tensor operations elsewhere), "numba" or "torch"; both give the same episodes.

    Episode i after ``set_seed(s)`` (or the ``seed`` argument) is scenario seed ``s + i``, handed out in
    reset order, so scenario seed k always yields the same scene whatever the batch size.

    The state is simulated in float64 as CrowdSim does with Python floats, the humans' ORCA in float32
    as RVO2 does; observations and rewards are given in ``dtype`` (float32 by default). With
    ``config.diversity`` the humans' radius, v_pref and ORCA parameters vary per episode and human.

    Specs:
        robot_state [B, 8]: goal (2), v_pref, position (2), velocity (2), radius (m, m/s); [B, 9] with
            the heading (rad) last for a unicycle or a differential drive (``config.robot``).
        human_states [B, N, 5]: position (2), velocity (2), radius, of the humans the robot's sensor sees
            (``config.sensor``, ``sgnav.sim.sensor``: field of view, range, occlusion, noise, dropout);
            zeros for the others.
        human_mask [B, N]: which humans are seen this step (bool; all of them by default).
        human_states_true [B, N, 5], only with a sensor that does not see everyone exactly or a crowd size
            per episode: the humans' true states, for evaluation and figures (a policy that reads them cheats).
        human_present [B, N], only with a crowd size per episode (``config.scene.num_humans_min``): which
            humans take part; the others are padding, never seen (``human_mask`` False), standing far away.
        scenario_seed [B]: the scenario seed of the running episode.
        d_min [B, 1]: smallest surface distance of the robot to a human or an obstacle during the last
            step (m; inf before one).
        outcome [B, 1]: 0 running, 1 success, 2 collision, 3 time-out (``sgnav.sim.rewards.Outcome``).
        collision_obstacle [B, 1]: the last step's collision touched a static obstacle (bool).
        obstacle_points [B, K, 3], only with ``config.obstacle_points`` K > 0: the closest point of each
            of the robot's K nearest obstacle edges, nearest first: x, y (m, world frame), 1 (0 in the
            rows beyond the scene's edges, which are all zero).
        lidar [B, beams], only with ``config.sensor.lidar.beams`` > 0: the LiDAR's ranges (m, in [0, range];
            ``sgnav.sim.lidar``), beams ordered by angle from the heading's right; stacked over time by
            ``sgnav.envs.transforms.lidar_history``.
        action [B]: index into the 81 commands of the robot's kinematics (CrowdNav's velocities for a
            holonomic robot); with ``action_type="continuous"`` the command [B, 2] in its box
            (holonomic: a velocity (m/s) in [-v_pref, v_pref]^2, scaled down to ``robot_v_pref`` if
            faster; unicycle: speed in [0, v_pref] and rotation (rad) within the rotation limit; differential
            drive: wheel speeds in [-v_pref, v_pref]); with ``action_type="velocity"`` a desired world
            velocity [B, 2] (m/s) in [-v_pref, v_pref]^2, tracked by the kinematics.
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
        backend: str | None = None,
    ) -> None:
        if action_type not in ACTION_TYPES:
            raise ValueError(f"unknown action_type {action_type!r}; expected one of {', '.join(ACTION_TYPES)}")
        if dtype not in NUMPY_DTYPES:
            raise ValueError(f"dtype must be torch.float32 or torch.float64, got {dtype}")
        sim = CrowdSim(num_envs, num_humans, scenario, robot_visible, config, device, backend)
        super().__init__(device=device, batch_size=torch.Size([sim.num_envs]))
        self.sim, self.cfg, self.actions = sim, sim.cfg, sim.actions
        self.num_envs, self.num_humans, self.scenario = sim.num_envs, sim.num_humans, scenario
        self.robot_visible, self.action_type, self.dtype = sim.robot_visible, action_type, dtype
        self.drive = sim.drive
        b, kw = self.num_envs, {"device": self.device}
        self._scenario_seed = torch.zeros(b, dtype=torch.long, **kw)
        # The last step's outputs that a reset's observation repeats, by their output names (a dict: its
        # items are set each step without nn.Module's slow __setattr__).
        self._last = {
            "d_min": torch.full((b, 1), torch.inf, dtype=dtype, **kw),
            "outcome": torch.zeros(b, 1, dtype=torch.long, **kw),
            "collision_obstacle": torch.zeros(b, 1, dtype=torch.bool, **kw),
        }
        none = torch.zeros(0, 2, dtype=STATE_DTYPE, **kw)
        self._edges = sim.edges if sim.edges is not None else (none, none)
        self._make_specs()
        self._set_seed(seed)

    def _make_specs(self) -> None:
        b, n, kw = self.batch_size, self.num_humans, {"device": self.device}
        self.observation_spec = Composite(
            robot_state=Unbounded(shape=(*b, 9 if self.drive.has_heading else 8), dtype=self.dtype, **kw),
            human_states=Unbounded(shape=(*b, n, 5), dtype=self.dtype, **kw),
            human_mask=Categorical(2, shape=(*b, n), dtype=torch.bool, **kw),
            scenario_seed=Unbounded(shape=b, dtype=torch.long, **kw),
            d_min=Unbounded(shape=(*b, 1), dtype=self.dtype, **kw),
            outcome=Categorical(len(Outcome), shape=(*b, 1), dtype=torch.long, **kw),
            collision_obstacle=Categorical(2, shape=(*b, 1), dtype=torch.bool, **kw),
            shape=b,
        )
        if self.cfg.obstacle_points:
            k = self.cfg.obstacle_points
            self.observation_spec["obstacle_points"] = Unbounded(shape=(*b, k, 3), dtype=self.dtype, **kw)
        if self.sim.partial_view:
            self.observation_spec["human_states_true"] = self.observation_spec["human_states"].clone()
        if self.sim.padded:
            self.observation_spec["human_present"] = Categorical(2, shape=(*b, n), dtype=torch.bool, **kw)
        if self.cfg.sensor.lidar.beams:
            scan = self.cfg.sensor.lidar
            self.observation_spec["lidar"] = Bounded(0.0, scan.range, shape=(*b, scan.beams), dtype=self.dtype, **kw)
        if self.action_type == "discrete":
            self.action_spec = Categorical(self.actions.shape[0], shape=b, dtype=torch.long, **kw)
        else:
            v = self.cfg.robot_v_pref
            low, high = command_bounds(self.drive, v) if self.action_type == "continuous" else ((-v, -v), (v, v))
            box = {"low": torch.tensor(low, dtype=self.dtype, **kw).expand(*b, 2).clone()}
            box["high"] = torch.tensor(high, dtype=self.dtype, **kw).expand(*b, 2).clone()
            self.action_spec = Bounded(**box, shape=(*b, 2), dtype=self.dtype, **kw)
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

    @property
    def next_scenario_seed(self) -> int:
        """The scenario seed the next reset row will get."""
        return self._seed_offset + self._episodes_started

    def _output(
        self,
        robot_state: torch.Tensor,
        human_states: torch.Tensor,
        human_mask: torch.Tensor,
        human_states_true: torch.Tensor,
        *,
        rows: torch.Tensor | None = None,
        **rest: torch.Tensor,
    ) -> TensorDict:
        """The env's output with the running episodes' seeds; ``human_states_true`` (the states the sensor read)
        goes in where the sensor's differ; ``rest`` adds d_min, outcome, collision_obstacle, done flags, reward.
        ``rows`` [R] (int64): the output of those rows alone (batch R), the other values being theirs."""
        if self.cfg.obstacle_points:
            pos = self.sim.robot_pos if rows is None else self.sim.robot_pos[rows]
            points = nearest_edge_points(pos, *self._edges, self.cfg.obstacle_points)
            rest["obstacle_points"] = points.to(self.dtype)
        if self.sim.partial_view:
            rest["human_states_true"] = human_states_true
        if self.sim.padded:
            present = self.sim.human_present
            rest["human_present"] = present.clone() if rows is None else present[rows]
        if self.cfg.sensor.lidar.beams:
            rest["lidar"] = self.sim.scan(rows).to(self.dtype)
        seeds = self._scenario_seed
        # Built unchecked, as torchrl's GymLikeEnv does: the values are fresh tensors of the specs' shapes,
        # and validating each one would cost more than the whole simulator step at batch 1.
        return TensorDict._new_unsafe(
            {
                "robot_state": robot_state,
                "human_states": human_states,
                "human_mask": human_mask,
                "scenario_seed": seeds.clone() if rows is None else seeds[rows],
                **rest,
            },
            batch_size=self.batch_size if rows is None else rows.shape,
            device=self.device,
        )

    def _observation(self, rows: torch.Tensor | None = None, **flags: torch.Tensor) -> TensorDict:
        """The current state's output (after a reset or ``set_state``), with the last step's d_min and outcome;
        ``rows`` [R] (int64): those rows' alone."""
        last = {k: v.clone() if rows is None else v[rows] for k, v in self._last.items()}
        return self._output(*self.sim.observe(self.dtype, rows), rows=rows, **last, **flags)

    def _start_episodes(self, mask: torch.Tensor) -> torch.Tensor:
        """Start the next scenario seeds in the rows where ``mask`` [B] is True; returns those rows [R]."""
        rows = torch.nonzero(mask).squeeze(-1)
        count = rows.numel()
        if count:
            seeds = np.arange(count, dtype=np.int64) + self._seed_offset + self._episodes_started
            self._episodes_started += count
            self.sim.reset_rows(rows, seeds)
            self._scenario_seed[rows] = torch.as_tensor(seeds, device=self.device)
            # New tensors, not in-place writes: the last step's output holds the old ones.
            last, rows_mask = self._last, mask.unsqueeze(-1)
            last["d_min"] = torch.where(rows_mask, torch.inf, last["d_min"])
            last["outcome"] = torch.where(rows_mask, Outcome.RUNNING, last["outcome"])
            last["collision_obstacle"] = last["collision_obstacle"] & ~rows_mask
        return rows

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(self.num_envs)
        else:
            mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self._start_episodes(mask)
        # The done flags are built here rather than by full_done_spec.zero(), which costs more than a reset.
        flags = torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)
        return self._observation(done=flags, terminated=flags.clone(), truncated=flags.clone())

    def _maybe_reset(self, root: TensorDict) -> TensorDict:
        """TorchRL's ``maybe_reset`` of the root the lean ``step_and_maybe_reset`` builds, with the new episodes'
        output built for the done rows alone (their LiDAR scans, obstacle points and observations, not the
        whole batch's), then merged as TorchRL's ``_update_during_reset`` merges a partial reset: an entry
        of both takes the reset's values in the done rows, one of the root alone (the action, a policy's
        outputs, nested ones included) zeros there; where every row is done, the root is updated with
        the reset's entries."""
        done = root._get_str("done", None)
        if not done.any():
            return root
        rows = self._start_episodes(done.reshape(self.num_envs))
        flags = torch.zeros(rows.numel(), 1, dtype=torch.bool, device=self.device)
        fresh = self._observation(rows, done=flags, terminated=flags.clone(), truncated=flags.clone())
        if rows.numel() == self.num_envs:
            return root.update(fresh)
        keys = list(root.keys())
        for key in keys:
            value, new = root._get_str(key, None), fresh._get_str(key, None)
            if is_tensor_collection(value):
                merged = value.apply(lambda t: t.index_fill(0, rows, 0))
            else:
                merged = value.index_fill(0, rows, 0) if new is None else value.index_copy(0, rows, new)
            root._set_str(key, merged, validated=True, inplace=False)
        # The reset's entries the root lacks, in the order TorchRL's TensorDict.where walks them (a set's).
        others = set(fresh.keys())
        for key in keys:
            others.discard(key)
        for key in others:
            new = fresh._get_str(key, None)
            blank = new.new_zeros((self.num_envs, *new.shape[1:]))
            root._set_str(key, blank.index_copy_(0, rows, new), validated=True, inplace=False)
        return root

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
        self.sim.set_state(
            human_pos=human_pos, human_vel=human_vel, human_goal=human_goal, robot_pos=robot_pos, robot_vel=robot_vel
        )
        return self._observation()

    def robot_command(self, action: torch.Tensor) -> torch.Tensor:
        """The robot's command [B, 2] (``sgnav.sim.drive``; a holonomic robot's velocity, m/s) for an action
        of this env's action spec."""
        if self.action_type == "discrete":
            return self.actions[action.long()]
        cmd, v = action.to(STATE_DTYPE), self.cfg.robot_v_pref
        if self.action_type == "velocity" and self.drive.has_heading:
            return track(self.drive, self.sim.robot_heading, cmd, v, self.cfg.time_step)
        return clip_command(self.drive, cmd, v)

    def human_velocities(self) -> torch.Tensor:
        """The humans' ORCA velocities [B, N, 2] (m/s) for the current state."""
        return self.sim.human_velocities()

    def _plain_call(self, tensordict: TensorDictBase) -> bool:
        """The call needs none of ``EnvBase.step``'s generic handling: a TensorDict of this env's batch and
        device with no partial-step mask or preset ``next``, no type checks asked for."""
        return (
            type(tensordict) is TensorDict
            and tensordict.batch_size == self.batch_size
            and tensordict.device == self.device
            and not self.run_type_checks
            and tensordict._get_str("next", None) is None
            and tensordict._get_str("_step", None) is None
        )

    def step(self, tensordict: TensorDictBase) -> TensorDictBase:
        """``EnvBase.step``, less its per-call work where it has nothing to do: ``_step`` builds every key of
        the specs in their shapes and dtypes, so TorchRL's reward reshape, done completion and checked
        ``set`` change nothing (tests/envs/test_crowd_env.py compares both paths key by key). Any other call
        (partial steps, a preset ``next``, another device, type checks) takes TorchRL's path."""
        if not self._plain_call(tensordict):
            return super().step(tensordict)
        tensordict._set_str("next", self._step(tensordict), validated=True, inplace=False)
        return tensordict

    def step_and_maybe_reset(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase]:
        """``EnvBase.step_and_maybe_reset`` (what a collector calls) with its ``step_mdp`` written out for this
        env's flat keys: the next root is the input's other entries (the action, a policy's outputs) with
        the observations and done flags of ``next``, as TorchRL's ``step_mdp`` builds it, then the done rows
        reset as TorchRL's ``maybe_reset`` resets them (``_maybe_reset``; tests/envs/test_crowd_env.py
        compares both paths key by key). Any call ``step`` leaves to TorchRL, a compiled env or a
        post-``step_mdp`` hook takes TorchRL's path."""
        if (
            not self._plain_call(tensordict)
            or self._post_step_mdp_hooks is not None
            or "_compiled_step_and_maybe_reset" in self.__dict__
        ):
            return super().step_and_maybe_reset(tensordict)
        nxt = self._step(tensordict)
        tensordict._set_str("next", nxt, validated=True, inplace=False)
        dropped = ("next", "_reset", *self.done_keys, *self.reward_keys)
        root = {k: v.copy() if is_tensor_collection(v) else v for k, v in tensordict.items() if k not in dropped}
        for key in (*self.observation_keys, *self.done_keys):  # _step writes them all (the specs' keys)
            root[key] = nxt._get_str(key, None)
        root = TensorDict._new_unsafe(root, batch_size=self.batch_size, device=self.device)
        return tensordict, self._maybe_reset(root)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        res = self.sim.step(self.robot_command(tensordict["action"]), self.dtype)
        self._last.update(d_min=res.d_min, outcome=res.outcome, collision_obstacle=res.collision_obstacle)
        return self._output(
            res.robot_state,
            res.human_states,
            res.human_mask,
            res.human_states_true,
            d_min=res.d_min,
            outcome=res.outcome,
            collision_obstacle=res.collision_obstacle,
            reward=res.reward,
            terminated=res.terminated,
            truncated=res.truncated,
            done=res.done,
        )
