"""Result tables: one evaluation per row or column, in the paper's metrics, with 95% bootstrap intervals
over episodes for the rates."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from sgnav.eval.evaluate import evaluate

BOOTSTRAP_SAMPLES = 2000


def bootstrap_interval(values: np.ndarray, *, samples: int = BOOTSTRAP_SAMPLES, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap interval of the mean of ``values`` [E] (resampling episodes)."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        raise ValueError("bootstrap_interval needs at least one value")
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, values.size, size=(samples, values.size))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)


def outcome_intervals(episodes_csv: str | Path) -> dict[str, tuple[float, float]]:
    """Bootstrap intervals of the success, collision and time-out rates from an ``episodes.csv``."""
    with Path(episodes_csv).open() as f:
        outcomes = np.array([row["outcome"] for row in csv.DictReader(f)])
    return {k: bootstrap_interval(outcomes == k) for k in ("success", "collision", "timeout")}


TABLE2_ROWS = (
    ("failures % (collision / time-out)", None),
    ("success %", "success_rate"),
    ("time to goal avg / p75 / p90 (s)", None),
    ("return (discounted)", "return_mean"),
    ("danger frequency %", "danger_frequency"),
    ("avg. min distance in danger (m)", "min_dist_mean"),
    ("path length (m)", "path_length_mean"),
)


def _cell(metrics: dict, ci: dict, label: str, key: str | None) -> str:
    def pct(x):
        return f"{100 * x:.1f}"

    if label.startswith("failures"):
        fail = 1 - metrics["success_rate"]
        lo, hi = 1 - ci["success"][1], 1 - ci["success"][0]
        return f"{pct(fail)} [{pct(lo)}, {pct(hi)}] ({pct(metrics['collision_rate'])} / {pct(metrics['timeout_rate'])})"
    if label.startswith("time to goal"):
        keys = ("time_to_goal_mean", "time_to_goal_p75", "time_to_goal_p90")
        return " / ".join("n/a" if metrics[k] is None else f"{metrics[k]:.2f}" for k in keys)
    value = metrics[key]
    if value is None:
        return "n/a"
    if key == "success_rate":
        return f"{pct(value)} [{pct(ci['success'][0])}, {pct(ci['success'][1])}]"
    if key == "danger_frequency":
        return pct(value)
    return f"{value:.2f}" if key != "min_dist_mean" else f"{value:.3f}"


def table2_markdown(columns: dict[str, tuple[dict, dict]]) -> str:
    """The Table 2 markdown for ``{column: (metrics.json dict, outcome_intervals)}``."""
    lines = ["| metric | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for label, key in TABLE2_ROWS:
        lines.append(f"| {label} | " + " | ".join(_cell(m, ci, label, key) for m, ci in columns.values()) + " |")
    first = next(iter(columns.values()))[0]
    notes = (
        f"\n{first['policy']} trained on circle crossing with 5 humans, tested without fine-tuning on "
        f"{first['episodes']} test episodes per column (scenario seeds {first['first_seed']}..). Brackets: 95% "
        f"percentile bootstrap over episodes ({BOOTSTRAP_SAMPLES} resamples). Return: CrowdNav's discounted "
        "return at the paper's reward scale. The paper's Table 2 values are not in the paper text this "
        "project has (only its caption), so no paper row is shown.\n"
    )
    return "# Table 2: generalisation of SG-HDRL to other crowds\n\n" + "\n".join(lines) + "\n" + notes


CSV_KEYS = (
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "time_to_goal_mean",
    "time_to_goal_p75",
    "time_to_goal_p90",
    "return_mean",
    "danger_frequency",
    "min_dist_mean",
    "path_length_mean",
)


def table2(cfgs: dict[str, DictConfig], out: str | Path) -> Path:
    """Evaluate each column's eval config (results under ``out/table2/<column>/``), then write
    ``out/table2.md`` and ``out/table2.csv``; returns the markdown path."""
    out = Path(out)
    columns = {}
    for name, cfg in cfgs.items():
        cfg.eval.out = str(out / "table2" / name.replace(" ", "_"))
        metrics = evaluate(cfg)
        columns[name] = (metrics, outcome_intervals(Path(cfg.eval.out) / "episodes.csv"))
    md = out / "table2.md"
    md.write_text(table2_markdown(columns))
    with (out / "table2.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["column", *CSV_KEYS, "success_ci_lo", "success_ci_hi"])
        for name, (m, ci) in columns.items():
            w.writerow([name, *[m[k] for k in CSV_KEYS], *ci["success"]])
    return md
