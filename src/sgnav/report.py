"""Figures, animations and the demo from the command line.

    python -m sgnav.report trajectories --policy orca --policy sg_hdrl=CKPT --seed 1000 --out traj.png
    python -m sgnav.report recording experiments/results/sil/seed_1000/recording --out sil.png
    python -m sgnav.report values --policy sg_hdrl=CKPT --seed 1000 [--step K] --out values.png
    python -m sgnav.report animate --policy sg_hdrl=CKPT --seed 1000 --out episode.gif   (or .mp4)
    python -m sgnav.report curves RUN [RUN2/log.csv.gz ...] [--label A ...] --out DIR
    python -m sgnav.report learning-curve RUN --episodes 500 --seed 1000 --every 5 --out DIR
    python -m sgnav.report select-best RUN --episodes 1000 --out DIR
    python -m sgnav.report demo [--episodes 100] [--out experiments/results/demo]
    python -m sgnav.report table1 [--condition circle] [--results experiments/results/table1]
        [--out experiments/results] [--notes FILE]
    python -m sgnav.report table2 [--policy sg_hdrl=CKPT ...] [--humans 2 4 5 6 8] [--large 10 15 --large-radius 5]
        [--episodes 500] [--out experiments/results] [env=paper]
    python -m sgnav.report cross [--results experiments/results] [--out experiments/results]
    python -m sgnav.report scenarios [--policy NAME=CKPT ...] [--scene corridor ...] [--episodes 500]
        [--out experiments/results]
    python -m sgnav.report obstacles [--scene corridor ...] [--episodes 500] [--out experiments/results]
    python -m sgnav.report bench [--results experiments/results/bench]
    python -m sgnav.report pick RUN_OR_CURVE [...] --margin 0.005 [--minutes 15] --out DIR
    python -m sgnav.report subgoals --policy sg_hdrl=CKPT [--policy sg_hdrl=CKPT2 --label A --label B] --out DIR
    python -m sgnav.report compare --group LABEL EVAL [EVAL ...] --group LABEL2 EVAL ... --out DIR

Trailing ``KEY=VALUE`` arguments are Hydra overrides of the eval config (``env.num_humans=8``,
``env=square_crossing``). Figures are drawn headless (Agg) unless ``--show`` opens a window.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shlex
import sys
from pathlib import Path

import matplotlib

from sgnav._conf import CONF_DIR
from sgnav.config import ConfigError
from sgnav.config.cli import refuse

log = logging.getLogger("sgnav.report")

SHIPPED = Path("experiments/checkpoints")
DEMO_POLICIES = ("orca", "lm_sarl", "sg_hdrl_l", "sg_hdrl")  # the methods of the paper's Fig. 6


def parse_policy(spec: str) -> tuple[str, str | None]:
    """'name' or 'name=checkpoint' -> (name, checkpoint or None)."""
    name, _, checkpoint = spec.partition("=")
    if not name:
        raise argparse.ArgumentTypeError(f"expected NAME or NAME=CHECKPOINT, got {spec!r}")
    return name, checkpoint or None


def eval_config(overrides: list[str]):
    """The composed eval config (``conf/eval.yaml``) with Hydra ``overrides``; its env and policy groups
    (what the figures run) are validated, so a bad override raises :class:`ConfigError` naming it."""
    from hydra import compose, initialize_config_dir

    from sgnav.config.check import validate
    from sgnav.config.cli import unknown_overrides
    from sgnav.config.schema import EnvSchema, EvalConfig, PolicySchema

    unknown = unknown_overrides(overrides, EvalConfig)
    if unknown:
        raise ConfigError(unknown)
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("eval", overrides)
    validate(cfg.env, EnvSchema, path="env.")
    validate(cfg.policy, PolicySchema, path="policy.")
    return cfg


def count(text: str) -> int:
    """An argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def index(text: str) -> int:
    """An argparse type: an integer >= 0 (a scenario seed, a step, a crowd size)."""
    return _int_at_least(text, 0)


def radius(text: str) -> float:
    """An argparse type: a length in m, > 0."""
    return _positive(text, "a length in m", "m")


def duration_min(text: str) -> float:
    """An argparse type: a duration in minutes, > 0."""
    return _positive(text, "a duration in minutes", "min")


def _positive(text: str, what: str, unit: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 {unit}, got {value}")
    return value


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
    return value


def _add_only(p: argparse.ArgumentParser) -> None:
    """A table command's ``--only``: which methods to evaluate, the others' stored evaluations reused."""
    p.add_argument("--only", action="append", default=None, metavar="NAME",
                   help="evaluate only this method (repeatable); the others' stored evaluations of the same config "
                   "are reused, refused where missing or made otherwise")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m sgnav.report", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def add(name: str, help: str, *, policies: str | None = None, overrides: bool = True) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help)
        if policies == "many":
            p.add_argument("--policy", type=parse_policy, action="append", required=True, help="NAME[=CHECKPOINT]")
        elif policies == "one":
            p.add_argument("--policy", type=parse_policy, required=True, help="NAME[=CHECKPOINT]")
        p.add_argument("--show", action="store_true", help="open a window instead of only writing files")
        if overrides:  # not beside another variadic positional, which argparse could not tell apart
            p.add_argument("overrides", nargs="*", help="Hydra overrides of the eval config, e.g. env.num_humans=8")
        return p

    p = add("trajectories", "one panel per policy on the same episode (paper Fig. 6)", policies="many")
    p.add_argument("--seed", type=index, default=1000, help="scenario seed (test episodes start at 1000)")
    p.add_argument("--every", type=count, default=8, help="draw discs every this many steps")
    p.add_argument("--out", type=Path, required=True)
    p = add(
        "recording",
        "trajectories of a fleet recording (role=recorder's out/recording/, a ROS 2 bag in MCAP)",
        overrides=False,
    )
    p.add_argument("bag", type=Path, help="the recording folder")
    p.add_argument("--every", type=count, default=8, help="draw discs every this many steps")
    p.add_argument("--out", type=Path, required=True)
    p = add("values", "low-level Q polar map, high-level Q bars at one step (paper Fig. 7), values CSV", policies="one")
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--step", type=index, default=None, help="step index (default: the decision closest to a human)")
    p.add_argument("--out", type=Path, required=True)
    p = add("animate", "an episode as .gif or .mp4", policies="one")
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, required=True)
    p = add(
        "curves",
        "training curves of runs (run folders or logs), and their validation rows",
        overrides=False,
    )
    p.add_argument("logs", nargs="+", type=Path)
    p.add_argument("--label", action="append", default=None, help="one per log (default: the run folder)")
    p.add_argument("--out", type=Path, required=True)
    p = add("learning-curve", "evaluate a run's snapshots on the test episodes")
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--every", type=count, default=1, help="every this many snapshots, and the last")
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, required=True)
    p = add("select-best", "validate a run's snapshots on validation seeds 0 .. N-1 and pick best.pt as training does")
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=count, default=1000)
    p.add_argument("--margin", type=float, default=None, help="success margin (default: the run's train.select_margin)")
    p.add_argument("--out", type=Path, required=True)
    p = add("demo", "evaluate the shipped SG-HDRL and draw its figures")
    p.add_argument("--episodes", type=count, default=100)
    p.add_argument("--seed", type=index, default=1000, help="first test seed; the figures use this episode")
    p.add_argument("--checkpoints", type=Path, default=SHIPPED, help="folder with <policy>_circle5.pt")
    p.add_argument("--out", type=Path, default=Path("experiments/results/demo"))
    p = add("table1", "Table 1 from the evaluations of the table1 sweep (experiments/sweeps/table1.yaml)")
    p.add_argument("--results", type=Path, default=Path("experiments/results/table1"), help="one folder per run")
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p.add_argument("--notes", type=Path, default=Path("experiments/sweeps/table1_notes.md"), help="appended if present")
    p.add_argument("--condition", default="circle", help="env.condition the evaluations were tested under")
    p = add("table2", "methods trained on 5 humans, tested on other crowd sizes and square crossing")
    p.add_argument(
        "--policy", type=parse_policy, action="append", help="NAME=CHECKPOINT (default: the shipped SG-HDRL)"
    )
    p.add_argument("--humans", type=index, nargs="+", default=[2, 4, 5, 6, 8], help="circle-crossing crowd sizes")
    p.add_argument("--large", type=index, nargs="*", default=[], help="crowd sizes on a circle of --large-radius")
    p.add_argument("--large-radius", type=radius, default=5.0, help="m, the circle radius of the --large columns")
    p.add_argument("--square", type=index, default=5, help="humans of the square-crossing column (0: none)")
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("scenarios", "shipped policies, zero-shot, on every new scene (the generalisation table)")
    p.add_argument(
        "--policy", type=parse_policy, action="append", help="NAME[=CHECKPOINT] (default: the five shipped methods)"
    )
    p.add_argument("--scene", action="append", default=None, help="a conf/env option (default: every new scene)")
    _add_only(p)
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("obstacles", "the learned policies reading the obstacle points, in the walled scenes (the obstacles table)")
    p.add_argument("--scene", action="append", default=None, help="a conf/env option (default: every walled one)")
    _add_only(p)
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("sensing", "shipped policies, zero-shot, through limited and noisy sensors (the sensing table)")
    p.add_argument(
        "--policy", type=parse_policy, action="append", help="NAME[=CHECKPOINT] (default: the five shipped methods)"
    )
    p.add_argument("--scene", action="append", default=None, help="a conf/env option (default: every sensor_* one)")
    _add_only(p)
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("kinematics", "each method driving each robot kinematics on circle crossing (the kinematics table)")
    p.add_argument(
        "--policy", type=parse_policy, action="append", help="NAME[=CHECKPOINT] (default: the five shipped methods)"
    )
    p.add_argument(
        "--kinematics", action="append", default=None, help="holonomic | unicycle | diff_drive (default: all)"
    )
    _add_only(p)
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("cross", "each learned method trained under one condition and tested under each", overrides=False)
    p.add_argument("--results", type=Path, default=Path("experiments/results"), help="the Table 1 sweeps' root")
    p.add_argument("--out", type=Path, default=Path("experiments/results"))
    p = add("pick", "what the selection rule and success alone pick among recorded validations", overrides=False)
    p.add_argument("sources", nargs="+", type=Path, help="run folders, training logs or select-best learning_curve.csv")
    p.add_argument("--margin", type=float, required=True, help="the rule's success margin (train.select_margin)")
    p.add_argument(
        "--minutes", type=duration_min, default=None, help="only the validations of each run's first MINUTES (wall_min)"
    )
    p.add_argument("--out", type=Path, required=True)
    p = add("subgoals", "how often the high level picks each subgoal on the test episodes", policies="many")
    p.add_argument("--label", action="append", default=None, help="one per --policy (default: NAME or CHECKPOINT)")
    p.add_argument("--episodes", type=count, default=500)
    p.add_argument("--seed", type=index, default=1000)
    p.add_argument("--out", type=Path, required=True)
    p = add("compare", "recipes side by side: each seed's evaluation, each recipe's mean +- std", overrides=False)
    p.add_argument(
        "--group",
        nargs="+",
        action="append",
        required=True,
        metavar="LABEL EVAL",
        help="a recipe's label, then its evaluation folders (one per training seed); the first group is the baseline",
    )
    p.add_argument("--out", type=Path, required=True)
    p = add("bench", "the benchmark tables (bench.md) from make bench's JSON lines", overrides=False)
    p.add_argument("--results", type=Path, default=Path("experiments/results/bench"), help="bench.jsonl's folder")
    return parser


def _trace(spec: tuple[str, str | None], seed: int, overrides: list[str]):
    from sgnav.eval.trace import trace_policy

    name, checkpoint = spec
    cfg = eval_config([f"policy={name}", *overrides])
    return trace_policy(cfg.env, cfg.policy, checkpoint, seed)[0]


def _save(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (``.png`` added when it names no format, as matplotlib does); returns
    the file written."""
    path = path if path.suffix else path.with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def table2_configs(args: argparse.Namespace) -> dict[str, dict]:
    """The eval configs of Table 2, ``{policy: {column: cfg}}``: each ``--policy`` on circle crossing with
    each of ``--humans``, each of ``--large`` on a circle of ``--large-radius``, and square crossing with
    ``--square`` humans, all on the env the overrides give (``env=paper``: the paper's humans)."""
    policies = args.policy or [("sg_hdrl", str(SHIPPED / "sg_hdrl_circle5.pt"))]
    cfgs: dict[str, dict] = {}
    for name, checkpoint in policies:
        if name in cfgs:
            raise SystemExit(f"--policy {name} given twice")
        common = [
            f"policy={name}",
            f"checkpoint={checkpoint}" if checkpoint else "checkpoint=null",
            f"eval.episodes={args.episodes}",
            f"eval.seed={args.seed}",
            "eval.progress=false",
            *args.overrides,
        ]
        columns = {f"circle {n}": [f"env.num_humans={n}"] for n in args.humans}
        columns |= {
            f"circle {n} (r {args.large_radius:g} m)": [f"env.num_humans={n}", f"env.circle_radius={args.large_radius}"]
            for n in args.large
        }
        if args.square:
            columns[f"square {args.square}"] = ["env.scenario=square_crossing", f"env.num_humans={args.square}"]
        cfgs[name] = {column: eval_config([*common, *extra]) for column, extra in columns.items()}
    return cfgs


def _check_only(args: argparse.Namespace, names: list[str]) -> None:
    """Refuse an ``--only`` that names no method of the table."""
    unknown = sorted(set(args.only or ()) - set(names))
    if unknown:
        raise SystemExit(f"--only {', '.join(unknown)}: not a method of this table ({', '.join(names)})")


def _shipped_methods() -> list[tuple[str, str | None]]:
    """The shipped ORCA, LM-SARL, SARL, SG-HDRL-L and SG-HDRL, as (policy, checkpoint or None)."""
    from sgnav.eval.tables import TABLE1_METHODS

    return [(name, None if name == "orca" else str(SHIPPED / f"{name}_circle5.pt"))
            for name, _ in TABLE1_METHODS if name != "sg_hdrl_paper_hp"]  # fmt: skip


def _table_configs(
    args: argparse.Namespace, scenes: list[str], methods: list[tuple[str, str, str | None, list[str]]]
) -> dict[str, dict]:
    """``{scene: {method: eval cfg}}`` for ``methods`` as (method, policy, checkpoint or None, overrides)."""
    _check_only(args, [method for method, *_ in methods])
    return {
        scene: {
            method: eval_config(
                [
                    f"env={scene}",
                    f"policy={name}",
                    f"checkpoint={checkpoint}" if checkpoint else "checkpoint=null",
                    f"eval.episodes={args.episodes}",
                    f"eval.seed={args.seed}",
                    "eval.progress=false",
                    *overrides,
                    *args.overrides,
                ]
            )
            for method, name, checkpoint, overrides in methods
        }
        for scene in scenes
    }


def scenario_configs(args: argparse.Namespace, table: str = "scenarios") -> dict[str, dict]:
    """The eval configs of a generalisation table (``table``: scenarios or sensing), ``{scene: {policy: cfg}}``:
    each ``--policy`` (default: the shipped ORCA, LM-SARL, SARL, SG-HDRL-L and SG-HDRL) on each ``--scene``
    (default: every one of the table's)."""
    from sgnav.eval.generalisation import TABLES

    policies = args.policy or _shipped_methods()
    names = [name for name, _ in policies]
    for name in names:
        if names.count(name) > 1:
            raise SystemExit(f"--policy {name} given twice")
    scenes = args.scene or [option for option, _ in TABLES[table][1]]
    return _table_configs(args, scenes, [(name, name, checkpoint, []) for name, checkpoint in policies])


def obstacle_configs(args: argparse.Namespace) -> dict[str, dict]:
    """The eval configs of the obstacles table, ``{scene: {method: cfg}}``: the shipped ORCA, LM-SARL, SARL,
    SG-HDRL-L and SG-HDRL and the SG-HDRL trained among the pillars (``make obstacle-policy``) on each ``--scene``
    (default: every walled one), the learned ones reading the obstacle points as static humans."""
    from sgnav.eval.generalisation import OBSTACLE_POINTS, TABLES, TRAINED_WITH_OBSTACLES

    def row(method: str, name: str, checkpoint: str | None) -> tuple[str, str, str | None, list[str]]:
        # each row names its method (eval.method): two of them run the same policy
        reads = [] if checkpoint is None else ["policy.obstacle_nodes=true"]
        return method, name, checkpoint, [f"env.obstacle_points={OBSTACLE_POINTS}", *reads, f"eval.method={method}"]

    methods = [row(name, name, checkpoint) for name, checkpoint in _shipped_methods()]
    methods.append(row(TRAINED_WITH_OBSTACLES[0], "sg_hdrl", str(SHIPPED / "sg_hdrl_pillars5_obstacles.pt")))
    scenes = args.scene or [option for option, _ in TABLES["obstacles"][1]]
    return _table_configs(args, scenes, methods)


def kinematics_configs(args: argparse.Namespace) -> tuple[dict[str, dict], dict[str, list[str]]]:
    """The eval configs of the kinematics table, ``{kinematics: {policy: (cfg, trained on)}}``, and the
    policies each kinematics cannot run (SG-HDRL's checkpoints run on their own kinematics only)."""
    from sgnav.checkpoint import load_checkpoint
    from sgnav.eval.kinematics_table import INDEX_POLICIES
    from sgnav.eval.tables import TABLE1_METHODS
    from sgnav.sim.config import drive_config
    from sgnav.sim.drive import KINEMATICS

    policies = args.policy or _shipped_methods()
    _check_only(args, [name for name, _ in policies])
    kinds = args.kinematics or list(KINEMATICS)
    for kind in kinds:
        if kind not in KINEMATICS:
            raise SystemExit(f"--kinematics {kind!r}: expected one of {', '.join(KINEMATICS)}")
    cfgs: dict[str, dict] = {kind: {} for kind in kinds}
    skipped: dict[str, list[str]] = {kind: [] for kind in kinds}
    labels = dict(TABLE1_METHODS)
    for name, checkpoint in policies:
        trained = "-"
        if checkpoint is not None:
            trained = drive_config(getattr(load_checkpoint(checkpoint).config.env, "robot", None)).kind
        for kind in kinds:
            if name in INDEX_POLICIES and kind != trained:
                skipped[kind].append(f"{labels.get(name, name)} (`{checkpoint}`, {trained})")
                continue
            if name in cfgs[kind]:
                raise SystemExit(f"--policy {name} given twice for the {kind} robot")
            overrides = [
                "env=circle_crossing",
                f"env.robot.kinematics={kind}",
                f"policy={name}",
                f"checkpoint={checkpoint}" if checkpoint else "checkpoint=null",
                f"eval.episodes={args.episodes}",
                f"eval.seed={args.seed}",
                "eval.progress=false",
                *args.overrides,
            ]
            cfgs[kind][name] = (eval_config(overrides), trained)
    return cfgs, skipped


def run(args: argparse.Namespace) -> list[Path]:
    """Carry out one report command; returns the files written."""
    import matplotlib.pyplot as plt

    from sgnav.eval import plots

    written: list[Path] = []
    live = None
    if args.command == "trajectories":
        traces = [_trace(spec, args.seed, args.overrides) for spec in args.policy]
        written.append(_save(plots.trajectory_figure(traces, every=args.every), args.out))
    elif args.command == "recording":
        from sgnav.bridge.recording import recording_trace

        written.append(_save(plots.trajectory_figure([recording_trace(args.bag)], every=args.every), args.out))
    elif args.command == "values":
        from sgnav.eval.demo import interesting_step

        trace = _trace(args.policy, args.seed, args.overrides)
        step = interesting_step(trace) if args.step is None else args.step
        written.append(_save(plots.action_value_figure(trace, step), args.out))
        written.append(plots.write_action_values(trace, step, args.out.with_suffix(".csv")))
    elif args.command == "animate":
        from sgnav.eval.animate import save_animation

        trace = _trace(args.policy, args.seed, args.overrides)
        written.append(save_animation(trace, args.out))
        if args.show:
            from sgnav.eval.animate import episode_animation

            live = episode_animation(trace)  # kept referenced until the window closes
    elif args.command == "curves":
        labels = args.label or [(p if p.is_dir() else p.parent).name for p in args.logs]
        if len(labels) != len(args.logs):
            raise SystemExit(f"--label given {len(labels)} times for {len(args.logs)} logs")
        logs = dict(zip(labels, args.logs, strict=True))
        for x in ("frames", "wall_min"):
            written.append(_save(plots.training_curves(logs, x=x), args.out / f"training_curves_{x}.png"))
        written.append(plots.write_validations(logs, args.out / "validation.csv"))
    elif args.command == "learning-curve":
        from sgnav.eval.learning_curve import learning_curve, write_curve

        cfg = eval_config(args.overrides)
        out = write_curve(learning_curve(args.run, cfg.env, args.episodes, args.seed, args.every), args.out)
        written += [out / "learning_curve.csv", out / "learning_curve.png"]
    elif args.command == "select-best":
        from sgnav.eval.learning_curve import select_best

        if args.overrides:
            raise SystemExit(f"select-best validates in the run's training env, without overrides: {args.overrides}")
        select_best(args.run, args.episodes, args.out, args.margin)
        names = ("learning_curve.csv", "learning_curve.png", "best.pt", "selection.json")
        written += [args.out / name for name in names]
    elif args.command == "demo":
        from sgnav.eval.demo import run_demo

        checkpoints = {n: None if n == "orca" else str(args.checkpoints / f"{n}_circle5.pt") for n in DEMO_POLICIES}
        for path in checkpoints.values():
            if path is not None and not Path(path).is_file():
                raise SystemExit(f"demo needs the shipped checkpoint {path} (run from the repository root)")
        cfgs = {
            name: eval_config(
                [
                    f"policy={name}",
                    f"checkpoint={checkpoints[name]}" if checkpoints[name] else "checkpoint=null",
                    f"eval.episodes={args.episodes}",
                    f"eval.seed={args.seed}",
                    f"eval.out={args.out}",
                    "eval.progress=false",
                    *args.overrides,
                ]
            )
            for name in DEMO_POLICIES
        }
        result = run_demo(cfgs, checkpoints, args.out, args.seed)
        written += list(result["paths"].values())
    elif args.command == "table1":
        from sgnav.eval.tables import table1

        if args.overrides:
            raise SystemExit(f"table1 reads finished evaluations and takes no Hydra overrides, got {args.overrides}")

        notes = args.notes.read_text() if args.notes.is_file() else ""
        written += [table1(args.results, args.out, notes, args.condition), args.out / "table1_headline.md",
                    args.out / "table1_social.md"]  # fmt: skip
        written.append(args.out / "table1.csv")
    elif args.command == "table2":
        from sgnav.eval.tables import table2

        written += [table2(table2_configs(args), args.out), args.out / "table2.csv"]
    elif args.command == "scenarios":
        from sgnav.eval.generalisation import generalisation_table

        cfgs = scenario_configs(args)
        written += [generalisation_table(cfgs, args.out, only=args.only), args.out / "scenarios.csv"]
    elif args.command == "obstacles":
        from sgnav.eval.generalisation import generalisation_table

        cfgs = obstacle_configs(args)
        written += [generalisation_table(cfgs, args.out, "obstacles", args.only), args.out / "obstacles.csv"]
    elif args.command == "sensing":
        from sgnav.eval.generalisation import generalisation_table

        cfgs = scenario_configs(args, "sensing")
        written += [generalisation_table(cfgs, args.out, "sensing", args.only), args.out / "sensing.csv"]
    elif args.command == "kinematics":
        from sgnav.eval.kinematics_table import kinematics_table

        written += [kinematics_table(*kinematics_configs(args), args.out, args.only), args.out / "kinematics.csv"]
    elif args.command == "cross":
        from sgnav.eval.tables import cross_table

        written += [cross_table(args.results, args.out), args.out / "cross.csv"]
    elif args.command == "pick":
        from sgnav.eval.learning_curve import picks, picks_markdown

        results = [picks(src, args.margin, args.minutes) for src in args.sources]
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "picks.json").write_text(json.dumps(results, indent=2) + "\n")
        command = "python -m sgnav.report " + shlex.join(args.argv)
        (args.out / "picks.md").write_text(picks_markdown(results) + f"\nWritten by `{command}`.\n")
        written += [args.out / "picks.json", args.out / "picks.md"]
    elif args.command == "subgoals":
        from sgnav.eval.subgoals import subgoal_figure, write_counts
        from sgnav.eval.trace import trace_policy

        labels = args.label or [ckpt or name for name, ckpt in args.policy]
        if len(labels) != len(args.policy) or len(set(labels)) != len(labels):
            raise SystemExit(f"--label: one distinct label per --policy, got {labels} for {len(args.policy)}")
        traces = {}
        for label, (name, ckpt) in zip(labels, args.policy, strict=True):
            cfg = eval_config([f"policy={name}", *args.overrides])
            traces[label] = trace_policy(cfg.env, cfg.policy, ckpt, args.seed, args.episodes)
        written.append(write_counts(traces, args.out / "subgoals.csv"))
        written.append(_save(subgoal_figure(traces), args.out / "subgoals.png"))
    elif args.command == "compare":
        from sgnav.eval.compare import compare

        groups: dict[str, list[Path]] = {}
        for label, *folders in args.group:
            if not folders or label in groups:
                raise SystemExit(f"--group {label!r}: each group needs a new label and at least one evaluation folder")
            groups[label] = [Path(f) for f in folders]
        command = "python -m sgnav.report " + shlex.join(args.argv)
        written += [compare(groups, args.out, command), args.out / "compare.csv"]
    elif args.command == "bench":
        from sgnav.bench_tables import write_bench_tables

        written.append(write_bench_tables(args.results))
    if args.show:
        plt.show()
        del live
    return written


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else argv  # the command as typed, for the files that cite it
    if args.show and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or sys.platform != "linux"):
        raise SystemExit("--show needs a display (DISPLAY is not set); drop --show to only write files")
    if not args.show:
        matplotlib.use("Agg")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    logging.getLogger("matplotlib").setLevel(logging.WARNING)
    try:
        written = run(args)
    except ConfigError as err:
        refuse(err)
    for path in written:
        log.info("wrote %s", path)


if __name__ == "__main__":
    main()
