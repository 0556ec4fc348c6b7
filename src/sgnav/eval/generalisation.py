"""The generalisation table: shipped policies, zero-shot, on scenes and humans they were not trained on.

Each (scene, method) cell is one evaluation (``sgnav.eval.evaluate``) under
``out/scenarios/<scene>/<method>/``; the markdown has one table per scene with the outcome rates (a
collision split into humans and obstacles), their 95% bootstrap intervals for success, and the time to goal.
"""

from __future__ import annotations

import csv
from collections.abc import Collection
from pathlib import Path

from omegaconf import DictConfig

from sgnav.eval.evaluate import evaluate
from sgnav.eval.results import stored_metrics
from sgnav.eval.tables import BOOTSTRAP_SAMPLES, TABLE1_METHODS, outcome_intervals
from sgnav.policies.registry import get_policy

SCENES = (
    ("parallel_traffic", "parallel traffic"),
    ("perpendicular_traffic", "perpendicular traffic"),
    ("corridor", "corridor (two-way flow between walls)"),
    ("doorway", "doorway (bottleneck)"),
    ("circle_pillars", "circle crossing with pillars"),
    ("sfm_humans", "circle crossing, social-force humans"),
    ("hsfm_humans", "circle crossing, headed social-force humans"),
    ("linear_humans", "circle crossing, straight-line humans"),
    ("mixed_humans", "circle crossing, a mixed crowd (ORCA / SFM / linear, half of it sees the robot)"),
)
"""The scenes of the table: ``conf/env/<option>.yaml`` and how the table names it."""
SENSING = (
    ("sensor_fov", "circle crossing, a 120° field of view"),
    ("sensor_range", "circle crossing, a 4 m range"),
    ("sensor_occlusion", "circle crossing, occlusion by humans"),
    ("sensor_noise", "circle crossing, noise (0.1 m, 0.1 m/s) and 10% dropout"),
    ("sensor_onboard", "circle crossing, an onboard sensor (120°, 4 m, occlusion, noise, dropout)"),
)
"""The sensing table's conditions (``env.sensor``): the robot sees less than every human exactly."""
OBSTACLE_SCENES = tuple(
    (option, label) for option, label in SCENES if option in ("corridor", "doorway", "circle_pillars")
)
"""The obstacles table's scenes: those with walls or pillars."""
OBSTACLE_POINTS = 4
"""How many obstacle points the learned networks read in the obstacles table (``env.obstacle_points``)."""
TRAINED_WITH_OBSTACLES = ("sg_hdrl_pillars", "SG-HDRL, trained among the pillars")
"""The obstacles table's method trained with the obstacle points (``make obstacle-policy``) and its label."""
METHOD_LABELS = dict((*TABLE1_METHODS, TRAINED_WITH_OBSTACLES))
"""How the tables name each method (``eval.method``)."""
TABLES = {
    "scenarios": ("Generalisation to other scenes and humans", SCENES),
    "sensing": ("Limited and noisy sensing", SENSING),
    "obstacles": ("Reading the obstacles", OBSTACLE_SCENES),
}
"""Each table this module writes: its title and its scenes."""

CSV_KEYS = (
    "success_rate",
    "collision_human_rate",
    "collision_obstacle_rate",
    "timeout_rate",
    "time_to_goal_mean",
    "path_length_mean",
    "danger_frequency",
)


def _row(method: str, metrics: dict, ci: dict) -> str:
    def pct(x: float) -> str:
        return f"{100 * x:.1f}"

    time = "n/a" if metrics["time_to_goal_mean"] is None else f"{metrics['time_to_goal_mean']:.2f}"
    # evaluations from before the key came: the policy's registry entry (no network read obstacles then)
    sees = "yes" if metrics.get("sees_obstacles", get_policy(metrics["policy"]).sees_obstacles) else "no"
    lo, hi = ci["success"]
    return (
        f"| {METHOD_LABELS.get(method, method)} | {sees} | {pct(metrics['success_rate'])} [{pct(lo)}, {pct(hi)}]"
        f" | {pct(metrics['collision_human_rate'])} | {pct(metrics['collision_obstacle_rate'])}"
        f" | {pct(metrics['timeout_rate'])} | {time} |"
    )


def generalisation_markdown(
    scenes: dict[str, dict[str, tuple[dict, dict]]], checkpoints: dict[str, str | None], table: str = "scenarios"
) -> str:
    """The markdown of ``table`` (one of :data:`TABLES`) for ``{scene option: {method: (metrics.json dict,
    outcome_intervals)}}``."""
    title, known = TABLES[table]
    labels = dict(known)
    blocks = []
    for scene, methods in scenes.items():
        first = next(iter(methods.values()))[0]
        head = (
            f"## {labels.get(scene, scene)} (`env={scene}`, {first['num_humans']} humans)\n\n"
            "| method | sees obstacles | success % | collision: humans % | collision: obstacles % | time-out % "
            "| time to goal (s) |\n|---|---|---|---|---|---|---|"
        )
        blocks.append("\n".join([head, *(_row(m, metrics, ci) for m, (metrics, ci) in methods.items())]))
    first = next(iter(next(iter(scenes.values())).values()))[0]
    if table == "obstacles":
        return f"# {title}\n\n" + "\n\n".join(blocks) + "\n" + _obstacle_notes(first, checkpoints)
    trained = "; ".join(f"{METHOD_LABELS.get(m, m)}: `{c}`" for m, c in checkpoints.items() if c)
    notes = (
        f"\nZero-shot: every learned method was trained on circle crossing with 5 of CrowdNav's ORCA humans and "
        f"no obstacles ({trained}), and none of them observes obstacles; ORCA has the obstacles on its map. "
        f"{_cells_note(first)}\n"
    )
    if table == "sensing":
        notes += (
            "\nNone of the learned methods was trained with limited sensing: each sees only the humans its "
            "sensor reports (ST-GANet attends over the humans seen so far, each as last seen; LM-SARL and "
            "SARL over those seen now; ORCA avoids those seen now).\n"
        )
    return f"# {title}\n\n" + "\n\n".join(blocks) + "\n" + notes


def _cells_note(first: dict) -> str:
    """What every table's cells are: the episodes, the humans, the outcomes' split, the intervals, the time."""
    return (
        f"{first['episodes']} test episodes per cell (scenario seeds {first['first_seed']}..); the humans "
        "ORCA with an invisible robot, as in CrowdNav, but where the scene says otherwise. A collision with a wall "
        "or a pillar counts under obstacles (also when a human is touched in the same step). Brackets: 95% "
        f"percentile bootstrap over episodes ({BOOTSTRAP_SAMPLES} resamples). Time to goal: mean over "
        "successful episodes."
    )


def _obstacle_notes(first: dict, checkpoints: dict[str, str | None]) -> str:
    method = TRAINED_WITH_OBSTACLES[0]
    shipped = "; ".join(f"{METHOD_LABELS.get(m, m)}: `{c}`" for m, c in checkpoints.items() if c and m != method)
    trained = f" (`{checkpoints[method]}`)" if checkpoints.get(method) else ""
    return (
        f"\nEvery learned method reads the {OBSTACLE_POINTS} obstacle points the robot observes (the closest "
        f"point of each of its {OBSTACLE_POINTS} nearest obstacle edges, `env.obstacle_points={OBSTACLE_POINTS}`) "
        "as static humans of radius 0 (`policy.obstacle_nodes=true`); ORCA has the obstacles on its map. "
        f"The last row's SG-HDRL{trained} was trained that way on circle crossing with pillars "
        "(`make obstacle-policy`); the others are the shipped circle-crossing policies, trained without "
        f"obstacles, here zero-shot ({shipped}). {_cells_note(first)}\n"
    )


def generalisation_table(
    cfgs: dict[str, dict[str, DictConfig]],
    out: str | Path,
    table: str = "scenarios",
    only: Collection[str] | None = None,
) -> Path:
    """Evaluate ``{scene option: {method: eval cfg}}`` (results under ``out/<table>/<scene>/<method>/``),
    then write ``out/<table>.md`` and ``out/<table>.csv``; returns the markdown path. ``table``: one of
    :data:`TABLES`; ``only``: evaluate these methods, take the others' stored evaluations of the same
    configs (``sgnav.eval.results.stored_metrics``)."""
    if table not in TABLES:
        raise ValueError(f"unknown table {table!r}; expected one of {', '.join(TABLES)}")
    out = Path(out)
    scenes: dict[str, dict[str, tuple[dict, dict]]] = {}
    checkpoints: dict[str, str | None] = {}
    for scene, methods in cfgs.items():
        scenes[scene] = {}
        for method, cfg in methods.items():
            cfg.eval.out = str(out / table / scene / method)
            metrics = evaluate(cfg) if only is None or method in only else stored_metrics(cfg)
            scenes[scene][method] = (metrics, outcome_intervals(Path(cfg.eval.out) / "episodes.csv"))
            checkpoints[method] = cfg.checkpoint
    md = out / f"{table}.md"
    md.write_text(generalisation_markdown(scenes, checkpoints, table))
    with (out / f"{table}.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scene", "method", *CSV_KEYS, "success_ci_lo", "success_ci_hi"])
        for scene, methods in scenes.items():
            for method, (m, ci) in methods.items():
                w.writerow([scene, method, *[m[k] for k in CSV_KEYS], *ci["success"]])
    return md
