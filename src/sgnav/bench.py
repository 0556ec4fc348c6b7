"""``python -m sgnav.bench``: simulator, policy and training throughput, one JSON line per measurement.

Each line has ``name``, ``value``, ``unit`` and, where the CrowdNav-style reference
(``sgnav.sim.reference``: one environment at a time, one pyrvo simulator per human) was measured
in the same run, ``reference`` and ``ratio``.
"""

from __future__ import annotations

import itertools
import json
import logging
import resource
import statistics
import tempfile
import time

import hydra
import numpy as np
import torch
from hydra import compose
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict, TensorDictBase
from torch.profiler import ProfilerActivity, profile, record_function
from torchrl.envs import EnvBase
from torchrl.objectives import DQNLoss as TorchRLDQNLoss

from sgnav._conf import CONF_DIR
from sgnav.bench_rounds import Stepper, interleaved_rates, median_ratio, rate
from sgnav.checkpoint import load_checkpoint
from sgnav.config import validate_as
from sgnav.config.cli import run_cli
from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.envs.factory import make_env
from sgnav.envs.gym import CrowdNavGymEnv
from sgnav.policies import get_policy
from sgnav.policies.lm_sarl import VALUE_POLICIES, build_value, lookahead_policy
from sgnav.policies.sg_hdrl import build_modules, env_transforms, hierarchical
from sgnav.sim.config import crowdnav_config
from sgnav.sim.reference import CrowdSimReference, unsupported
from sgnav.sim.threads import torch_threads
from sgnav.train.collectors import make_collector
from sgnav.train.dqn import DQNLoss
from sgnav.train.loop import low_level_batch, train
from sgnav.train.value_loop import train_value


def _emit(record: dict) -> None:
    # Results go to stdout as JSON lines, the bench's output format.
    print(json.dumps(record), flush=True)  # noqa: T201


def env_stepper(env: EnvBase, action: int, warmup_steps: int) -> Stepper:
    """One ``step_and_maybe_reset`` of the whole batch per call (returns the batch's env steps), a fixed
    action, automatic partial resets; the env is reset and stepped ``warmup_steps`` times first."""
    td = env.reset()
    act = torch.full((env.num_envs,), action, dtype=torch.long)

    def step() -> int:
        nonlocal td
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
        return env.num_envs

    for _ in range(warmup_steps):
        step()
    return step


def env_steps_per_s(env: EnvBase, action: int, min_seconds: float, warmup_steps: int) -> float:
    """Env steps per second (summed over the batch) with a fixed action and automatic partial resets."""
    return rate(env_stepper(env, action, warmup_steps), min_seconds)


def scene_reference_stepper(env_cfg, warmup_steps: int) -> Stepper:
    """One scene step per call of the per-scene reference of a scene (``sgnav.sim.scene_reference``): its
    library's own loop, episodes of ``time_limit`` run back to back, after ``warmup_steps`` steps
    (pysocialforce compiles its helpers on the first)."""
    from sgnav.sim.scene_reference import SceneReference

    cfg = crowdnav_config(env_cfg)
    ref = SceneReference(env_cfg.scenario, int(env_cfg.num_humans), cfg)
    episode = int(cfg.time_limit / cfg.time_step)
    seed, steps = 2000, 0
    ref.reset(seed)
    for _ in range(max(1, warmup_steps)):
        ref.step()
    ref.reset(seed)

    def step() -> int:
        nonlocal seed, steps
        ref.step()
        steps += 1
        if steps % episode == 0:
            seed += 1
            ref.reset(seed)
        return 1

    return step


def lidar_scans_per_s(env: CrowdNavEnv, seconds: float) -> tuple[float, float]:
    """Scans per second of the env's LiDAR on its current states: the batched scan (``sgnav.sim.lidar``:
    compiled on the CPU) and the per-scene numpy reference
    (``sgnav.sim.lidar_reference``) looping over the batch's first scenes."""
    from sgnav.sim.lidar_reference import scan_scene

    sim, cfg = env.sim, env.sim.sensor.lidar
    none = np.zeros((0, 2))
    starts, ends = (e.cpu().numpy() for e in sim.edges) if sim.edges is not None else (none, none)
    robot, heading = sim.robot_pos.cpu().numpy(), sim.robot_heading.cpu().numpy()
    humans, radius = sim.human_pos.cpu().numpy(), sim.human_radius.cpu().numpy()

    def batched() -> int:
        sim.scan()
        return env.num_envs

    def reference() -> int:
        # One scene at a time: its rate does not depend on the batch, so a few of the batch's scenes tell it.
        scenes = min(env.num_envs, 16)
        for i in range(scenes):
            scan_scene(robot[i], heading[i], humans[i], radius[i], starts, ends, cfg.beams, cfg.fov, cfg.range)
        return scenes

    rates = []
    for fn in (batched, reference):
        fn()  # the first call compiles the batched scan
        rates.append(rate(fn, seconds))
    return rates[0], rates[1]


def _rounded(rates: list[float]) -> list[float]:
    return [round(r, 1) for r in rates]


def bench_scenes(b: DictConfig) -> None:
    """The new scenes, human models, kinematics and sensors: the compiled step at each of
    ``bench.scene_num_envs``, beside the scene's per-scene reference where its humans have one (ORCA with
    obstacles: pyrvo; SFM: pysocialforce), beside CrowdNav's own loop where its humans are ORCA
    (``sgnav.sim.reference``: one pyrvo simulator per human, with the scene's obstacles, the robot and its
    reward) and beside the first scene of ``bench.scenes`` (the plain step) at the same batch in the same run;
    a LiDAR's scan also alone, beside a per-scene numpy ray-caster.

    At each batch the env and the scene's references (at one env also TorchRL's generic path and floor)
    take turns over ``bench.scene_rounds`` rounds of ``bench.scene_round_seconds`` each
    (``sgnav.bench_rounds``): a rate is its rounds' median, a ratio the median of the rounds' ratios, and
    the records keep each round's rates. A reference's own record has the median of all its rounds in
    the scene, and those rounds."""
    plain: dict[int, float] = {}
    rounds, seconds, warmup = int(b.scene_rounds), float(b.scene_round_seconds), int(b.warmup_steps)
    for scene in b.scenes:
        env_cfg = compose(config_name="bench", overrides=[f"env={scene}"]).env
        n = int(env_cfg.num_humans)
        where = {"scene": scene, "scenario": env_cfg.scenario, "humans": env_cfg.humans.model, "num_humans": n}
        refs: dict[str, Stepper] = {}
        if b.reference and env_cfg.humans.model in ("orca", "sfm"):
            refs["reference"] = scene_reference_stepper(env_cfg, warmup)
        if b.reference and unsupported(crowdnav_config(env_cfg), bool(env_cfg.robot_visible)) is None:
            # What users of CrowdNav compare with: its own loop (a simulator per human, the robot and its reward).
            refs["crowdnav_reference"] = crowdnav_stepper(n, env_cfg, int(b.action))
        ref_rounds: dict[str, list[float]] = {name: [] for name in refs}
        for num_envs in b.scene_num_envs:
            env = CrowdNavEnv(int(num_envs), n, env_cfg.scenario, bool(env_cfg.robot_visible), 2000,
                              config=crowdnav_config(env_cfg))  # fmt: skip
            work = {"value": (env_stepper(env, int(b.action), warmup), seconds)}
            if num_envs == 1:
                generic = TorchRLPath(1, n, env_cfg.scenario, bool(env_cfg.robot_visible), 2000, config=env.cfg)
                work["torchrl_path"] = (env_stepper(generic, int(b.action), warmup), seconds)
                # The most any env with these keys reaches through TorchRL's step_and_maybe_reset.
                work["torchrl_floor"] = (env_stepper(TrivialEnv(env), 0, warmup), seconds)
            work |= {name: (step, seconds) for name, step in refs.items()}
            got = interleaved_rates(work, rounds)
            for name in refs:
                ref_rounds[name] += got[name]
            rate = statistics.median(got["value"])
            record = {"name": "scene_env", **where, "num_envs": int(num_envs), "value": round(rate, 1),
                      "unit": "env steps/s", "threads": torch.get_num_threads(),
                      "rounds": _rounded(got["value"])}  # fmt: skip
            for name, ratio in (("reference", "ratio"), ("crowdnav_reference", "crowdnav_ratio")):
                if name in got:
                    record |= {name: round(statistics.median(got[name]), 1), f"{name}_rounds": _rounded(got[name]),
                               ratio: round(median_ratio(got["value"], got[name]), 2)}  # fmt: skip
            if num_envs == 1:
                for name in ("torchrl_path", "torchrl_floor"):
                    record |= {name: round(statistics.median(got[name]), 1), f"{name}_rounds": _rounded(got[name])}
                record["lean_speedup"] = round(median_ratio(got["value"], got["torchrl_path"]), 2)
                for name, ratio in (("reference", "floor_ratio"), ("crowdnav_reference", "floor_crowdnav_ratio")):
                    if name in got:
                        record[ratio] = round(median_ratio(got["torchrl_floor"], got[name]), 2)
            plain.setdefault(int(num_envs), rate)
            record |= {"plain_scene": b.scenes[0], "plain_ratio": round(rate / plain[int(num_envs)], 2)}
            _emit(record)
            if env.sim.sensor.lidar.beams:
                scans, ref = lidar_scans_per_s(env, float(b.reference_seconds))
                _emit({"name": "lidar_scan", **where, "num_envs": int(num_envs), "beams": env.sim.sensor.lidar.beams,
                       "value": round(scans, 1), "unit": "scans/s", "reference": round(ref, 1),
                       "reference_kind": "numpy, one scene at a time", "ratio": round(scans / ref, 2)})  # fmt: skip
        if "reference" in ref_rounds:
            kind = "pyrvo, one simulator per scene" if env_cfg.humans.model == "orca" else "pysocialforce"
            _emit({"name": "scene_reference", **where, "reference_kind": kind,
                   "value": round(statistics.median(ref_rounds["reference"]), 1),
                   "unit": "scene steps/s (humans only)", "rounds": _rounded(ref_rounds["reference"])})  # fmt: skip
        if "crowdnav_reference" in ref_rounds:
            _emit({"name": "scene_crowdnav_reference", **where,
                   "value": round(statistics.median(ref_rounds["crowdnav_reference"]), 1),
                   "unit": "env steps/s (CrowdNav-style: a pyrvo simulator per human, robot and reward)",
                   "rounds": _rounded(ref_rounds["crowdnav_reference"])})  # fmt: skip


def crowdnav_stepper(num_humans: int, env_cfg, action: int) -> Stepper:
    """One env step per call of the CrowdNav-style reference (``sgnav.sim.reference``), episodes run back
    to back."""
    cfg = crowdnav_config(env_cfg)
    ref = CrowdSimReference(num_humans, env_cfg.scenario, bool(env_cfg.robot_visible), cfg)
    vx, vy = (float(v) for v in CrowdNavEnv(1, 0).actions[action])
    seed = 2000
    ref.reset(seed)

    def step() -> int:
        nonlocal seed
        _, outcome, _ = ref.step(vx, vy)
        if outcome:
            seed += 1
            ref.reset(seed)
        return 1

    return step


def reference_steps_per_s(num_humans: int, env_cfg, action: int, seconds: float) -> float:
    """Steps per second of the CrowdNav-style reference, episodes run back to back."""
    return rate(crowdnav_stepper(num_humans, env_cfg, action), seconds)


class TrivialEnv(EnvBase):
    """A TorchRL env with CrowdNavEnv's specs whose step returns the same precomputed tensors, wrapped in
    a new TensorDict as CrowdNavEnv does (unchecked).

    It does no work of its own, so its steps/s is TorchRL's per-step cost for these keys: the floor
    any CrowdNavEnv step sits on.
    """

    def __init__(self, like: CrowdNavEnv) -> None:
        super().__init__(batch_size=like.batch_size)
        self.num_envs = like.num_envs
        self.observation_spec = like.observation_spec.clone()
        self.action_spec = like.action_spec.clone()
        self.reward_spec = like.reward_spec.clone()
        self.full_done_spec = like.full_done_spec.clone()
        out = self.observation_spec.zero()
        out.update(self.full_done_spec.zero())
        self._reset_values = out.to_dict()
        out.set("reward", self.reward_spec.zero())
        self._step_values = out.to_dict()

    def _wrap(self, values: dict) -> TensorDictBase:
        return TensorDict._new_unsafe(dict(values), batch_size=self.batch_size, device=self.device)

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        return self._wrap(self._reset_values)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._wrap(self._step_values)

    def _set_seed(self, seed: int | None) -> None:
        return None


def gym_steps_per_s(num_humans: int, env_cfg, action: int, seconds: float, warmup_steps: int) -> float:
    """Steps per second of the gymnasium env (``sgnav/CrowdNav-v0``), episodes run back to back."""
    env = CrowdNavGymEnv(num_humans, env_cfg.scenario, bool(env_cfg.robot_visible), crowdnav_config(env_cfg))
    env.reset(seed=2000)

    def step() -> int:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
        return 1

    for _ in range(warmup_steps):
        step()
    return rate(step, seconds)


def _us_per_call(fn, calls: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return 1e6 * (time.perf_counter() - start) / calls


class TorchRLPath(CrowdNavEnv):
    """CrowdNavEnv stepped through TorchRL's generic ``EnvBase.step`` and ``step_and_maybe_reset``, whose
    per-call work CrowdNavEnv's own skip where they have nothing to do: the baseline of their speed-up."""

    step = EnvBase.step
    step_and_maybe_reset = EnvBase.step_and_maybe_reset


def sim_step_us(env: CrowdNavEnv, action: int, steps: int) -> float:
    """Microseconds per call of the simulator's step alone (no TorchRL), on the env's current episodes."""
    vel = env.robot_command(torch.full((env.num_envs,), action, dtype=torch.long))
    return _us_per_call(lambda: env.sim.step(vel, env.dtype), steps)


def step_overheads_us(env: CrowdNavEnv, action: int, calls: int, reset_rows: int) -> dict[str, float]:
    """Microseconds per call of each layer of a step and of a partial reset of ``reset_rows`` rows:
    the simulator's step, CrowdNavEnv's ``_step``, its public ``step`` and TorchRL's generic one around
    ``_step``, CrowdNavEnv's ``_reset`` and TorchRL's ``reset``."""
    td = env.reset()
    td["action"] = torch.full((env.num_envs,), action, dtype=torch.long)
    vel = env.robot_command(td["action"])
    mask = torch.zeros(env.num_envs, 1, dtype=torch.bool)
    mask[torch.linspace(0, env.num_envs - 1, reset_rows).long()] = True
    partial = TensorDict({"_reset": mask}, batch_size=env.batch_size)
    return {
        "sim_step": _us_per_call(lambda: env.sim.step(vel, env.dtype), calls),
        "env_step": _us_per_call(lambda: env._step(td), calls),
        "public_step": _us_per_call(lambda: env.step(td.clone(False)), calls),
        "torchrl_step": _us_per_call(lambda: EnvBase.step(env, td.clone(False)), calls),
        "env_reset": _us_per_call(lambda: env._reset(partial), calls),
        "torchrl_reset": _us_per_call(lambda: env.reset(partial.clone()), calls),
    }


def rvo2_scene_costs(num_humans: int, env_cfg, scenes: int) -> dict[str, float]:
    """ORCA alone on the same crowd states, microseconds per scene: RVO2's own ``doStep`` (pyrvo, one
    simulator per scene, timed around the call) and the compiled kernel on one thread.

    The states are the humans of ``scenes`` episodes of the env (robot standing still), sampled every
    6 steps over the first 60: the crowd while it crosses, where most of the ORCA work is.
    """
    import pyrvo

    from sgnav.sim.crowd_sim import ORCA_DTYPE
    from sgnav.sim.kinematics import preferred_velocity
    from sgnav.sim.orca_kernel import orca_kernel

    cfg = crowdnav_config(env_cfg)
    env = CrowdNavEnv(scenes, num_humans, env_cfg.scenario, False, 2000, config=cfg)
    td, sim, frames = env.reset(), env.sim, []
    for t in range(60):
        td["action"] = torch.zeros(scenes, dtype=torch.long)
        _, td = env.step_and_maybe_reset(td)
        if t % 6 == 0:
            pref = preferred_velocity(sim.human_pos, sim.human_goal)
            frames.append([x.to(ORCA_DTYPE).numpy().copy() for x in (sim.human_pos, sim.human_vel, pref)])
    pos, vel, pref = (np.concatenate([f[k] for f in frames]) for k in range(3))
    m, n, o = pos.shape[0], num_humans, cfg.orca
    r = np.full((m, n), cfg.scene.human_radius + o.radius_margin, np.float32)
    speed, nd, th = (np.full((m, n), v, np.float32) for v in (cfg.scene.human_v_pref, o.neighbor_dist, o.time_horizon))
    args = (pos, vel, r, pref, speed, nd, th, cfg.time_step, o.max_neighbors, None, 1)
    orca_kernel(*args)
    start = time.perf_counter()
    orca_kernel(*args)
    kernel = 1e6 * (time.perf_counter() - start) / m
    total = 0.0
    for j in range(m):
        rvo = pyrvo.RVOSimulator(
            cfg.time_step, o.neighbor_dist, o.max_neighbors, o.time_horizon, o.time_horizon, 0.3, 1
        )
        for i in range(n):
            p, v = (float(pos[j, i, 0]), float(pos[j, i, 1])), (float(vel[j, i, 0]), float(vel[j, i, 1]))
            rvo.add_agent(p, o.neighbor_dist, o.max_neighbors, o.time_horizon, o.time_horizon, float(r[j, i]), 1.0, v)
            rvo.set_agent_pref_velocity(i, (float(pref[j, i, 0]), float(pref[j, i, 1])))
        start = time.perf_counter()
        rvo.do_step()
        total += time.perf_counter() - start
    return {"rvo2_do_step": 1e6 * total / m, "kernel": kernel, "scenes": m}


PROFILED = ("orca.neighbors", "orca.half_planes", "orca.linear_program2", "orca.linear_program3")


def profile_step(env: CrowdNavEnv, action: int, steps: int) -> dict[str, float]:
    """Milliseconds per env step spent in each labelled ORCA phase and in the whole step (torch.profiler)."""
    td = env.reset()
    act = torch.full((env.num_envs,), action, dtype=torch.long)
    td["action"] = act
    _, td = env.step_and_maybe_reset(td)
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            td["action"] = act
            with record_function("env.step_and_maybe_reset"):
                _, td = env.step_and_maybe_reset(td)
    totals = {
        e.key: e.cpu_time_total / 1e3 / steps
        for e in prof.key_averages()
        if e.key in (*PROFILED, "env.step_and_maybe_reset")
    }
    return {k: round(v, 3) for k, v in totals.items()}


def _train_config(policy: str, overrides: list[str]) -> DictConfig:
    return compose(config_name="config", overrides=[f"policy={policy}", *overrides])


def _fresh_greedy(policy: str, batch: int):
    """An env of ``batch`` rows with the transforms ``policy`` reads, and its greedy policy with fresh weights."""
    cfg = _train_config(policy, [])
    entry = get_policy(policy)
    env = make_env(cfg.env, batch, 1000, transforms=entry.transforms(cfg.policy) if entry.transforms else None)
    if policy in VALUE_POLICIES:
        greedy = lookahead_policy(build_value(cfg.policy), cfg.policy, crowdnav_config(cfg.env))[0]
    else:
        greedy = build_modules(cfg.policy).policy(explore=False)
    return env, greedy


def policy_decisions_per_s(policy: str, batch: int, seconds: float) -> float:
    """Greedy decisions per second of ``policy`` (fresh weights: the cost does not depend on them)."""
    env, greedy = _fresh_greedy(policy, batch)
    td = env.reset()

    def decide() -> int:
        greedy(td.clone())
        return batch

    decide()
    return rate(decide, seconds)


def policy_latency_ms(policy: str, repeats: int) -> float:
    """Median time (ms) of one greedy decision for one robot on one thread (the on-car figure)."""
    with torch_threads(1):
        env, greedy = _fresh_greedy(policy, 1)
        td = env.reset()
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            greedy(td.clone())
            times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times[repeats // 10 :])


def dqn_update_ms(policy: str, updates: int) -> dict[str, float]:
    """CPU ms per low-level gradient update of ``policy`` (sg_hdrl or sg_hdrl_l) on one thread, with the
    training loop's loss (``sgnav.train.dqn``) and with torchrl's ``DQNLoss`` (the same three network passes,
    its parameters swapped in for each), double DQN, on one batch of ``train.batch_size`` transitions
    collected with random actions; the median of 5 alternating rounds of ``updates`` each."""
    cfg = _train_config(policy, [])
    tc = cfg.train
    with torch_threads(1), torch.enable_grad():
        torch.manual_seed(0)
        modules = build_modules(cfg.policy)
        modules.low_greedy.eps.fill_(1.0)
        if modules.high_greedy is not None:
            modules.high_greedy.eps.fill_(1.0)
        collector, _ = make_collector("sync", cfg, env_transforms, 2000, modules.policy(explore=True), 0)
        data = next(iter(collector))
        collector.shutdown()
        data["demo"] = torch.zeros(data.shape + (1,), dtype=torch.bool)
        batch = low_level_batch(data, hierarchical(cfg.policy), float(tc.alpha), 0.0, float(tc.gamma_l))
        batch = batch[: int(tc.batch_size)]
        ours = DQNLoss(modules.low_value, float(tc.gamma_l), True, reward="low_reward")
        theirs = TorchRLDQNLoss(modules.low_value, loss_function="l2", delay_value=True, double_dqn=True,
                                action_space="categorical")  # fmt: skip
        theirs.set_keys(reward="low_reward")
        theirs.make_value_estimator(gamma=float(tc.gamma_l))
        times: dict[str, list[float]] = {"ours": [], "torchrl": []}
        for _ in range(5):
            for name, loss in (("ours", ours), ("torchrl", theirs)):
                opt = torch.optim.Adam(modules.low_value.parameters(), lr=0.0, foreach=True)
                start = time.process_time()
                for _ in range(updates):
                    value = loss(batch)["loss"]
                    opt.zero_grad()
                    value.backward()
                    opt.step()
                times[name].append(1e3 * (time.process_time() - start) / updates)
    return {name: statistics.median(ms) for name, ms in times.items()}


def _cpu_seconds() -> float:
    """CPU time (s) of this process and of its children that have ended (the async collector's worker)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def training_throughput(
    policy: str, minutes: float, collector: str = "sync", parallel_levels: bool = False
) -> dict[str, float]:
    """Env frames/s, gradient updates/s and CPU core-seconds per 1M frames of the default training loop with
    ``collector`` (sync or async) and ``train.parallel_levels``, over a short real run without
    demonstrations (for lm_sarl / sarl: of the TD stage, after a short imitation stage whose wall time is
    not counted; its CPU time is)."""
    with tempfile.TemporaryDirectory() as out:
        cfg = _train_config(
            policy,
            [
                f"train.out={out}",
                f"train.time_budget_min={minutes}",
                f"train.collector={collector}",
                f"train.parallel_levels={parallel_levels}",
                "policy.demo_frames=null",  # the steady loop, not the ORCA warm start of sg_hdrl_l
                "logger=none",
                "train.progress=false",
                "train.val_interval_frames=100000000",
                "train.value.val_interval_frames=100000000",
                "train.imitation.episodes=100",
                "train.imitation.epochs=1",
            ],
        )
        threads = torch.get_num_threads()  # training sets its own (train.threads); later measurements keep ours
        cpu = _cpu_seconds()
        try:
            with torch.enable_grad():
                counters = load_checkpoint((train_value if policy in VALUE_POLICIES else train)(cfg)).state["counters"]
        finally:
            torch.set_num_threads(threads)
        cpu = _cpu_seconds() - cpu
    wall = counters["wall_s"] - counters.get("imitation_s", 0.0)
    return {
        "frames_per_s": counters["frames"] / wall,
        "updates_per_s": counters["updates"] / wall,
        "core_s_per_1M_frames": cpu / counters["frames"] * 1e6,
    }


def _emit_summary(per_env: dict[tuple[str, int, int], float]) -> None:
    """The simulator's scaling figures from the measured per-env costs (us per env step), one line each."""
    sizes = sorted({key[2] for key in per_env if key[0] == "numba"})
    crowds = sorted({key[1] for key in per_env if key[0] == "numba"})
    for n in crowds:
        if (256 in sizes) and (4096 in sizes):
            spread = per_env["numba", n, 256] / per_env["numba", n, 4096]
            _emit({"name": "per_env_cost_256_vs_4096", "num_humans": n, "value": round(spread, 2), "unit": "x"})
    if 5 in crowds:
        for n in crowds:
            if n != 5:
                best = min(per_env["numba", n, s] for s in sizes)
                best5 = min(per_env["numba", 5, s] for s in sizes)
                _emit({"name": "per_env_cost_vs_5_humans", "num_humans": n, "value": round(best / best5, 2),
                       "unit": "x (best batch each)"})  # fmt: skip


@hydra.main(config_path=CONF_DIR, config_name="bench", version_base="1.3")
def main(cfg: DictConfig) -> None:
    validate_as(cfg, "bench")
    # stdout carries the JSON lines only.
    for name in ("sgnav", "torchrl"):
        logging.getLogger(name).setLevel(logging.WARNING)
    torch.set_grad_enabled(False)
    if cfg.bench.threads is not None:
        torch.set_num_threads(int(cfg.bench.threads))
    b = cfg.bench
    per_env: dict[tuple[str, int, int], float] = {}
    for crowd in b.crowds:
        env_cfg = OmegaConf.merge(cfg.env, crowd)
        n = int(crowd.num_humans)
        where = {"num_humans": n, "circle_radius": env_cfg.circle_radius}
        reference = None
        if b.reference:
            reference = reference_steps_per_s(n, env_cfg, int(b.action), float(b.reference_seconds))
            _emit({"name": "crowdnav_style_reference", **where, "value": round(reference, 1), "unit": "env steps/s"})

        def ratio(rate: float, reference=reference) -> dict:
            return {} if reference is None else {"reference": round(reference, 1), "ratio": round(rate / reference, 2)}

        rate = gym_steps_per_s(n, env_cfg, int(b.action), float(b.min_seconds), int(b.warmup_steps))
        _emit({"name": "gym_env", **where, "value": round(rate, 1), "unit": "env steps/s", **ratio(rate)})
        floor = env_steps_per_s(
            TrivialEnv(CrowdNavEnv(1, n, config=crowdnav_config(env_cfg))), 0, float(b.min_seconds), 10
        )
        _emit({"name": "torchrl_trivial_env", **where, "num_envs": 1, "value": round(floor, 1), "unit": "env steps/s"})
        for backend in b.backends:
            for num_envs in b.num_envs if backend == "numba" else b.torch_num_envs:
                env = CrowdNavEnv(
                    int(num_envs),
                    n,
                    env_cfg.scenario,
                    bool(env_cfg.robot_visible),
                    2000,
                    config=crowdnav_config(env_cfg),
                    backend=backend,
                )
                rate = env_steps_per_s(env, int(b.action), float(b.min_seconds), int(b.warmup_steps))
                per_env[backend, n, int(num_envs)] = 1e6 / rate
                record = {
                    "name": "crowdnav_env",
                    "backend": backend,
                    "num_envs": int(num_envs),
                    **where,
                    "value": round(rate, 1),
                    "unit": "env steps/s",
                    "us_per_env_step": round(1e6 / rate, 3),
                    "sim_step_us": round(sim_step_us(env, int(b.action), max(1, int(b.profile_steps))), 1),
                    "threads": torch.get_num_threads(),
                    **ratio(rate),
                }
                if num_envs == 1:
                    record["trivial_env_ratio"] = round(rate / floor, 2)
                _emit(record)
                if b.profile and backend == "torch":
                    ms = profile_step(env, int(b.action), int(b.profile_steps))
                    _emit({"name": "crowdnav_env_profile", "backend": backend, "num_envs": int(num_envs), **where,
                           "unit": "ms per env step", **ms})  # fmt: skip
        if b.overhead_envs:
            b_envs, rows = int(b.overhead_envs), int(b.overhead_resets)
            env = CrowdNavEnv(
                b_envs, n, env_cfg.scenario, bool(env_cfg.robot_visible), 2000, config=crowdnav_config(env_cfg)
            )
            costs = step_overheads_us(env, int(b.action), 20 * max(1, int(b.profile_steps)), rows)
            layers = {k: round(v, 1) for k, v in costs.items()}
            _emit(
                {
                    "name": "crowdnav_env_layers",
                    **where,
                    "num_envs": b_envs,
                    "reset_rows": rows,
                    "unit": "us per call",
                    **layers,
                }
            )
        if b.rvo2_scenes:
            costs = rvo2_scene_costs(n, env_cfg, int(b.rvo2_scenes))
            _emit({"name": "orca_per_scene", **where, "unit": "us per scene (1 thread)",
                   **{k: round(v, 3) for k, v in costs.items()}})  # fmt: skip
    _emit_summary(per_env)
    bench_scenes(b)
    if b.bridge_messages:
        from sgnav.bridge.latency import command_latency_ms

        with tempfile.TemporaryDirectory() as certs:
            for name, tls in (("bridge_cmd_latency", False), ("bridge_cmd_latency_tls", True)):
                overrides = [f"zenoh.tls.enabled={str(tls).lower()}", f"zenoh.tls.certs={certs}"]
                lat = command_latency_ms(compose(config_name="bridge", overrides=overrides), int(b.bridge_messages))
                _emit(
                    {
                        "name": name,
                        "value": round(lat["median"], 3),
                        "unit": f"ms (one way, loopback, via the router{', mutual TLS' if tls else ''})",
                        **{k: round(v, 3) for k, v in lat.items() if k != "median"},
                        "messages": int(b.bridge_messages),
                    }
                )
    for policy in b.policies:
        for batch in b.policy_batches:
            rate = policy_decisions_per_s(policy, int(batch), float(b.min_seconds))
            _emit(
                {
                    "name": "policy_decisions",
                    "policy": policy,
                    "batch": int(batch),
                    "value": round(rate, 1),
                    "unit": "decisions/s",
                    "threads": torch.get_num_threads(),
                }
            )
        latency = policy_latency_ms(policy, int(b.latency_repeats))
        _emit(
            {"name": "policy_latency_batch1", "policy": policy, "value": round(latency, 3), "unit": "ms", "threads": 1}
        )
        if b.update_repeats and policy in ("sg_hdrl", "sg_hdrl_l"):
            ms = dqn_update_ms(policy, int(b.update_repeats))
            _emit({"name": "dqn_update_ms", "policy": policy, "value": round(ms["ours"], 2),
                   "torchrl": round(ms["torchrl"], 2), "ratio": round(ms["torchrl"] / ms["ours"], 2),
                   "unit": "CPU ms per low-level update (torchrl: its DQNLoss; 1 thread)"})  # fmt: skip
        frames_per_s = {}
        levels = [p for p in b.train_parallel_levels if not p or policy == "sg_hdrl"]  # one level: nothing to overlap
        for collector, parallel in itertools.product(b.train_collectors if b.train_minutes else [], levels):
            rates = training_throughput(policy, float(b.train_minutes), collector, bool(parallel))
            frames_per_s[collector, bool(parallel)] = rates["frames_per_s"]
            where = {"policy": policy, "collector": collector, "parallel_levels": bool(parallel)}
            _emit({"name": "train_frames", **where, "value": round(rates["frames_per_s"], 1), "unit": "env frames/s"})
            _emit({"name": "train_updates", **where, "value": round(rates["updates_per_s"], 2),
                   "unit": "gradient updates/s (one per level)"})  # fmt: skip
            _emit({"name": "train_core_seconds", **where, "value": round(rates["core_s_per_1M_frames"], 1),
                   "unit": "CPU core-s per 1M frames (all processes)"})  # fmt: skip
        if {("sync", False), ("async", False)} <= frames_per_s.keys():
            speedup = frames_per_s["async", False] / frames_per_s["sync", False]
            _emit({"name": "train_async_speedup", "policy": policy, "value": round(speedup, 2),
                   "unit": "x (async frames/s over sync)"})  # fmt: skip
        for (collector, parallel), rate in frames_per_s.items():
            if parallel and ("sync", False) in frames_per_s:
                _emit({"name": "train_parallel_levels_speedup", "policy": policy, "collector": collector,
                       "value": round(rate / frames_per_s["sync", False], 2),
                       "unit": "x (frames/s with train.parallel_levels over serial sync)"})  # fmt: skip


if __name__ == "__main__":
    run_cli(main, "bench")
