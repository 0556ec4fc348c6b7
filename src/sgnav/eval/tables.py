"""Result tables: one evaluation per row or column, in the paper's metrics, with 95% bootstrap intervals
over episodes for the rates."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from sgnav.eval.claims import BOOTSTRAP_SAMPLES, Verdict, claims, claims_markdown
from sgnav.eval.evaluate import evaluate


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


CONDITIONS = {
    "circle": "CrowdNav's identical humans",
    "paper": "the paper's diverse humans (env=paper)",
}
"""The env conditions the tables compare (``env.condition``) and how the tables name them."""


def condition_label(condition: str) -> str:
    """How the tables name ``condition`` (its own name where it is not one of :data:`CONDITIONS`)."""
    return CONDITIONS.get(condition, f"env condition {condition!r}")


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


def _table2_block(columns: dict[str, tuple[dict, dict]]) -> list[str]:
    lines = ["| metric | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for label, key in TABLE2_ROWS:
        lines.append(f"| {label} | " + " | ".join(_cell(m, ci, label, key) for m, ci in columns.values()) + " |")
    return lines


def table2_markdown(methods: dict[str, dict[str, tuple[dict, dict]]], checkpoints: dict[str, str] | None = None) -> str:
    """The Table 2 markdown for ``{method: {column: (metrics.json dict, outcome_intervals)}}``: one table
    per method, columns in the given order; ``checkpoints`` names each method's checkpoint in the notes."""
    first = next(iter(next(iter(methods.values())).values()))[0]
    conditions = {m.get("condition") for cols in methods.values() for m, _ in cols.values()}
    if len(conditions) != 1:
        raise ValueError(f"Table 2 columns were evaluated under different conditions {sorted(map(str, conditions))}")
    condition = conditions.pop()
    blocks = []
    for name, columns in methods.items():
        label = dict(TABLE1_METHODS).get(name, name)
        blocks.append((f"## {label}\n\n" if len(methods) > 1 else "") + "\n".join(_table2_block(columns)))
    where = "" if condition is None else f" The humans: {condition_label(condition)}."
    trained = "; ".join(f"{dict(TABLE1_METHODS).get(n, n)}: `{c}`" for n, c in (checkpoints or {}).items())
    notes = (
        f"\nEach method trained on circle crossing with 5 humans ({trained or 'its checkpoint'}), tested without "
        f"fine-tuning on {first['episodes']} test episodes per column (scenario seeds {first['first_seed']}..)."
        f"{where} Columns: the crowd size, and the circle radius where it is not the env's. Brackets: 95% "
        f"percentile bootstrap over episodes ({BOOTSTRAP_SAMPLES} resamples). Return: CrowdNav's discounted "
        "return at the paper's reward scale. The paper's Table 2 values are not in the paper text this "
        "project has (only its caption), so no paper row is shown.\n"
    )
    return "# Table 2: generalisation to other crowds\n\n" + "\n\n".join(blocks) + "\n" + notes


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


def table2(cfgs: dict[str, dict[str, DictConfig]], out: str | Path) -> Path:
    """Evaluate each method's column eval configs ``{method: {column: cfg}}`` (results under
    ``out/table2/<method>/<column>/``), then write ``out/table2.md`` and ``out/table2.csv``; returns the
    markdown path."""
    out = Path(out)
    methods: dict[str, dict[str, tuple[dict, dict]]] = {}
    for method, columns in cfgs.items():
        methods[method] = {}
        for name, cfg in columns.items():
            cfg.eval.out = str(out / "table2" / method / _slug(name))
            metrics = evaluate(cfg)
            methods[method][name] = (metrics, outcome_intervals(Path(cfg.eval.out) / "episodes.csv"))
    checkpoints = {m: str(next(iter(c.values())).checkpoint) for m, c in cfgs.items()}
    md = out / "table2.md"
    md.write_text(table2_markdown(methods, checkpoints))
    with (out / "table2.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "column", *CSV_KEYS, "success_ci_lo", "success_ci_hi"])
        for method, columns in methods.items():
            for name, (m, ci) in columns.items():
                w.writerow([method, name, *[m[k] for k in CSV_KEYS], *ci["success"]])
    return md


def _slug(column: str) -> str:
    """A column's folder name: ``circle 10 (r 5 m)`` -> ``circle_10_r5m``."""
    return "_".join(column.replace("(", "").replace(")", "").replace("r ", "r").replace(" m", "m").split())


TABLE1_METHODS = (
    ("orca", "ORCA"),
    ("lm_sarl", "LM-SARL"),
    ("sarl", "SARL"),
    ("sg_hdrl_l", "RN-ST-GANet (SG-HDRL-L)"),
    ("sg_hdrl", "SG-HDRL"),
    ("sg_hdrl_paper_hp", "SG-HDRL (paper hyper-parameters)"),
)


def _paper_row_values(failures, collisions, timeouts, times, ret, danger, min_dist) -> dict[str, tuple]:
    """One row of the paper's Table 1 keyed as :data:`TABLE1_KEYS`: (mean, spread), spread None where the
    paper gives none; metrics it does not report are absent."""
    avg, p75, p90 = times
    return {
        "failures": failures,
        "collisions": (collisions, None),
        "timeouts": (timeouts, None),
        "time_avg": avg,
        "time_p75": p75,
        "time_p90": p90,
        "return": ret,
        "danger": danger,
        "min_dist": min_dist,
    }


PAPER_TABLE1 = {
    # Paper Table 1 (mean ± its spread): failures %, collisions %, time-outs %, time to goal avg/p75/p90 (s),
    # average return, danger frequency %, average minimum distance (m).
    "orca": _paper_row_values(
        (57.0, 3.0), 56.6, 0.4, ((10.93, 1.82), (11.75, 1.63), (13.00, 0.94)), (0.81, 0.12), (30.0, 6.0), (0.08, 0.02)
    ),
    "lm_sarl": _paper_row_values(
        (7.0, 2.0), 7.0, 1.0, ((10.98, 0.24), (11.50, 0.34), (12.25, 0.36)), (5.35, 0.18), (14.0, 3.0), (0.16, 0.00)
    ),
    "sg_hdrl_l": _paper_row_values(
        (3.0, 1.0), 3.0, 0.0, ((11.26, 0.34), (12.00, 0.38), (12.75, 0.38)), (5.68, 0.19), (3.0, 2.0), (0.14, 0.01)
    ),
    "sg_hdrl": _paper_row_values(
        (1.0, 1.0), 1.0, 0.0, ((10.56, 0.25), (11.00, 0.23), (11.75, 0.14)), (5.98, 0.18), (4.0, 1.0), (0.15, 0.01)
    ),
}
TABLE1_GAP_KEYS = ("failures", "time_avg", "return", "danger", "min_dist")
"""The metrics compared with the paper's for the list of gaps under the table."""
TABLE1_KEYS = {
    "failures": lambda m: 100 * (1 - m["success_rate"]),
    "collisions": lambda m: 100 * m["collision_rate"],
    "timeouts": lambda m: 100 * m["timeout_rate"],
    "time_avg": lambda m: m["time_to_goal_mean"],
    "time_p75": lambda m: m["time_to_goal_p75"],
    "time_p90": lambda m: m["time_to_goal_p90"],
    "return": lambda m: m["return_undiscounted_mean"],
    "return_discounted": lambda m: m["return_mean"],
    "danger": lambda m: 100 * m["danger_frequency"],
    "min_dist": lambda m: m["min_dist_mean"],
    "path_length": lambda m: m["path_length_mean"],
}
SOCIAL_COLUMNS = (
    ("spl", "spl_mean", "SPL", 1.0, 3),
    ("path_irregularity", "path_irregularity_mean", "path irregularity (rad/m)", 1.0, 3),
    ("jerk", "jerk_mean", "jerk mean (m/s³)", 1.0, 2),
    ("jerk_max", "jerk_max_mean", "jerk max (m/s³)", 1.0, 2),
    ("min_ttc", "min_ttc_median", "min. time to collision, median (s)", 1.0, 2),
    ("intimate", "intimate_share_mean", "intimate %", 100.0, 1),
    ("personal", "personal_share_mean", "personal %", 100.0, 1),
    ("social", "social_share_mean", "social %", 100.0, 1),
    ("space_compliance", "space_compliance_mean", "space compliance %", 100.0, 1),
)
"""The social metrics in Table 1's CSV and its social table: (key, metrics.json key, header, scale,
digits); see :mod:`sgnav.eval.social_metrics` for their definitions. None for an evaluation written
before they were recorded."""


def _social_key(name: str, scale: float):
    return lambda m: None if m.get(name) is None else scale * m[name]


TABLE1_KEYS.update({k: _social_key(name, scale) for k, name, _, scale, _ in SOCIAL_COLUMNS})


def _episode_bootstrap(episodes_csv: Path) -> dict[str, tuple[float, float]]:
    """95% bootstrap intervals over the episodes of one evaluation: failures %, time to goal avg, returns."""
    with episodes_csv.open() as f:
        rows = list(csv.DictReader(f))
    outcome = np.array([r["outcome"] for r in rows])
    ci = {"failures": tuple(100 * x for x in bootstrap_interval(outcome != "success"))}
    times = np.array([float(r["time"]) for r in rows])[outcome == "success"]
    if times.size:
        ci["time_avg"] = bootstrap_interval(times)
    ci["return"] = bootstrap_interval(np.array([float(r["return_undiscounted"]) for r in rows]))
    ci["return_discounted"] = bootstrap_interval(np.array([float(r["return"]) for r in rows]))
    return ci


def table1_summary(runs: list[tuple[dict, Path]]) -> dict:
    """One method's figures from its evaluations ``[(metrics.json dict, episodes.csv path)]``, one per seed.

    With two or more seeds: ``value`` is the mean and ``spread`` the sample standard deviation over them
    (``kind`` "std"); with one: the value and 95% bootstrap intervals over episodes (``kind`` "ci").
    """
    sets = {(m["episodes"], m["first_seed"]) for m, _ in runs}
    if len(sets) != 1:
        raise ValueError(f"{runs[0][0]['policy']}: evaluations on different episode sets {sorted(sets)}")
    values = {k: [f(m) for m, _ in runs] for k, f in TABLE1_KEYS.items()}
    mean = {k: (None if any(x is None for x in v) else float(np.mean(v))) for k, v in values.items()}
    if len(runs) >= 2:
        spread = {k: (None if mean[k] is None else float(np.std(v, ddof=1))) for k, v in values.items()}
        return {"value": mean, "spread": spread, "kind": "std", "seeds": len(runs), "episodes": sets.pop()}
    return {"value": mean, "spread": _episode_bootstrap(runs[0][1]), "kind": "ci", "seeds": 1, "episodes": sets.pop()}


def _fmt(x: float | None, spread, kind: str, digits: int) -> str:
    if x is None:
        return "n/a"
    if spread is None:
        return f"{x:.{digits}f}"
    if kind == "std":
        return f"{x:.{digits}f} ± {spread:.{digits}f}"
    return f"{x:.{digits}f} [{spread[0]:.{digits}f}, {spread[1]:.{digits}f}]"


def _ours_row(label: str, s: dict) -> str:
    v, sp, kind = s["value"], s["spread"], s["kind"]
    cell = lambda k, d: _fmt(v[k], sp.get(k), kind, d)  # noqa: E731
    times = " / ".join(cell(k, 2) for k in ("time_avg", "time_p75", "time_p90"))
    failures = f"{cell('failures', 1)} ({v['collisions']:.1f} / {v['timeouts']:.1f})"
    seeds = f"{s['seeds']} seeds, ± std" if kind == "std" else "1 seed, [95% CI]"
    return (
        f"| {label} | sgnav ({seeds}) | {failures} | {times} | {cell('return', 2)} | {cell('return_discounted', 2)} | "
        f"{cell('danger', 1)} | {cell('min_dist', 3)} | {cell('path_length', 2)} |"
    )


def _paper_row(p: dict) -> str:
    pm = lambda k, d: f"{p[k][0]:.{d}f} ± {p[k][1]:.{d}f}"  # noqa: E731
    times = " / ".join(pm(k, 2) for k in ("time_avg", "time_p75", "time_p90"))
    failures = f"{pm('failures', 1)} ({p['collisions'][0]:.1f} / {p['timeouts'][0]:.1f})"
    return (
        f"| | paper | {failures} | {times} | {pm('return', 2)} | n/a | {pm('danger', 1)} | {pm('min_dist', 2)} | n/a |"
    )


def table1_gaps(summaries: dict[str, dict]) -> list[str]:
    """Metrics whose interval (our ± std or 95% CI) does not overlap the paper's mean ± spread."""
    gaps = []
    for name, s in summaries.items():
        if name not in PAPER_TABLE1:
            continue
        for key in TABLE1_GAP_KEYS:
            ours = s["value"][key]
            if ours is None:
                continue
            sp = s["spread"].get(key)
            lo, hi = (ours, ours) if sp is None else ((ours - sp, ours + sp) if s["kind"] == "std" else sp)
            p_mean, p_sd = PAPER_TABLE1[name][key]
            if hi < p_mean - p_sd or lo > p_mean + p_sd:
                gaps.append(f"{name} {key}: ours {ours:.3g} vs paper {p_mean:.3g} ± {p_sd:.3g}")
    return gaps


def table1_markdown(
    summaries: dict[str, dict], notes: str = "", verdicts: list[Verdict] | None = None, condition: str = "circle"
) -> str:
    """Table 1 in the paper's columns, our row (sgnav) above the paper's for each method, then the
    paper's claims decided on our evaluations (``verdicts``, see :mod:`sgnav.eval.claims`); ``condition``
    is the test env's (``env.condition``)."""
    lines = [
        "| method | source | failures % (collision / time-out) | time to goal avg / p75 / p90 (s) | "
        "avg. return | discounted return | danger frequency % | avg. min distance (m) | path length (m) |",
        "|---" * 9 + "|",
    ]
    for name, label in TABLE1_METHODS:
        if name in summaries:
            lines.append(_ours_row(label, summaries[name]))
            if name in PAPER_TABLE1:
                lines.append(_paper_row(PAPER_TABLE1[name]))
    gaps = table1_gaps(summaries)
    sets = {s["episodes"] for s in summaries.values()}
    if len(sets) != 1:
        raise ValueError(f"Table 1 rows were evaluated on different episode sets {sorted(sets)}")
    episodes, first = sets.pop()
    text = (
        f"# Table 1: circle crossing, 5 humans, {condition_label(condition)}\n\n" + "\n".join(lines) + "\n\n"
        f"{episodes} test episodes per evaluation (scenario seeds {first}..{first + episodes - 1}). "
        "Return: the average undiscounted sum of R_E (paper Eq. 8: +10 goal, -2.5 collision, discomfort "
        "penalty), as the paper's caption defines its column; discounted return: CrowdNav's sum_t "
        "0.9^(t dt v_pref) r_t at the same reward scale (ours only). Time to goal: "
        "successful episodes. Danger frequency: danger steps / all steps (time-outs counted to the limit); "
        "avg. min distance: mean d_min over danger steps (CrowdNav's definitions). ± : sample standard "
        "deviation over training seeds where several were evaluated; [lo, hi]: 95% percentile bootstrap over "
        f"the episodes of one seed ({BOOTSTRAP_SAMPLES} resamples; failures, time avg. and returns). SARL is "
        "CrowdNav's SARL, not in the paper.\n\n"
        "Metrics outside the paper's interval (our interval and the paper's mean ± spread do not overlap):\n\n"
        + ("\n".join(f"- {g}" for g in gaps) if gaps else "- none")
        + "\n"
    )
    if verdicts is not None:
        text += (
            "\n## The paper's claims\n\n"
            "Each claim is held when the 95% interval of the difference lies on its side of 0: a hierarchical "
            f"bootstrap ({BOOTSTRAP_SAMPLES} resamples of the training seeds, then of the test episodes within "
            "each; time to goal over successful episodes).\n\n" + claims_markdown(verdicts) + "\n"
        )
    return text + (f"\n## Notes\n\n{notes.strip()}\n" if notes.strip() else "")


def table1_social_markdown(summaries: dict[str, dict]) -> str:
    """The social metrics of Table 1's methods (:data:`SOCIAL_COLUMNS`), our rows only: the paper
    reports none of them."""
    lines = [
        "| method | " + " | ".join(header for _, _, header, _, _ in SOCIAL_COLUMNS) + " |",
        "|---" * (len(SOCIAL_COLUMNS) + 1) + "|",
    ]
    for name, label in TABLE1_METHODS:
        if name in summaries:
            s = summaries[name]
            v, sp, kind = s["value"], s["spread"], s["kind"]
            cells = [_fmt(v[k], sp.get(k) if kind == "std" else None, kind, d) for k, _, _, _, d in SOCIAL_COLUMNS]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    seeds = sorted({s["seeds"] for s in summaries.values()})
    return (
        "\n".join(lines) + "\n\n"
        "Table 1's evaluations. ± : sample standard deviation over the training seeds where several were "
        f"evaluated (seeds per method: {', '.join(map(str, seeds))}). SPL over every episode (a failure scores "
        "0); the others over the successful episodes; the time to collision is the median of the episodes' "
        "minima (n/a: that median is an episode never on a collision course, or the evaluation predates "
        "the metric). Definitions: `sgnav.eval.social_metrics`.\n"
    )


HEADLINE_COLUMNS = (
    "method",
    "source",
    "failures % (collision / time-out)",
    "time to goal avg / p75 / p90 (s)",
    "path length (m)",
)
"""The columns of Table 1 that the README's headline table shows."""


def headline_markdown(table1_text: str, columns: tuple[str, ...] = HEADLINE_COLUMNS) -> str:
    """The first table of a ``table1.md`` cut to ``columns`` (the README's headline, a pure function of
    the table, so a test can check the README's copy against it)."""
    rows = []
    for line in table1_text.splitlines():
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows:
            break
    if not rows:
        raise ValueError("no table in the text")
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        raise ValueError(f"the table has no column {missing[0]!r}; it has {rows[0]}")
    keep = [rows[0].index(c) for c in columns]
    lines = ["| " + " | ".join(columns) + " |", "|---" * len(columns) + "|"]
    lines += ["| " + " | ".join(r[i] for i in keep) + " |" for r in rows[2:]]
    return "\n".join(lines) + "\n"


def collect_runs(results: str | Path, condition: str = "circle") -> dict[str, list[tuple[dict, Path]]]:
    """Every evaluation under ``results`` (one folder per evaluated run, as the sweep writes), by method:
    ``[(metrics.json dict, episodes.csv path)]``, one per training seed. The method is the metrics'
    ``method`` (the eval's ``eval.method`` label), which defaults to the policy. Each must be circle
    crossing with 5 humans under ``condition`` (evaluations written before metrics named their
    condition are taken as they are)."""
    runs: dict[str, list[tuple[dict, Path]]] = {}
    for metrics_file in sorted(Path(results).glob("*/metrics.json")):
        m = json.loads(metrics_file.read_text())
        if m.get("scenario") != "circle_crossing" or m.get("num_humans") != 5:
            raise ValueError(
                f"{metrics_file}: Table 1 is circle crossing with 5 humans, found {m.get('scenario')} "
                f"with {m.get('num_humans')}"
            )
        if m.get("condition", condition) != condition:
            raise ValueError(
                f"{metrics_file}: evaluated under condition {m['condition']!r}, this table is {condition!r}"
            )
        runs.setdefault(m.get("method") or m["policy"], []).append((m, metrics_file.with_name("episodes.csv")))
    if not runs:
        raise ValueError(f"no evaluations (*/metrics.json) under {results}: run the table1 sweep first")
    return runs


def collect_table1(results: str | Path, condition: str = "circle") -> dict[str, dict]:
    """Summaries of every method under ``results`` (see :func:`collect_runs`)."""
    return {name: table1_summary(r) for name, r in collect_runs(results, condition).items()}


def table1(results: str | Path, out: str | Path, notes: str = "", condition: str = "circle") -> Path:
    """Write ``out/table1.md``, its headline columns (``out/table1_headline.md``, see
    :func:`headline_markdown`), its social metrics (``out/table1_social.md``) and ``out/table1.csv`` from
    the evaluations under ``results``, which were tested under ``condition``."""
    out = Path(out)
    runs = collect_runs(results, condition)
    summaries = {name: table1_summary(r) for name, r in runs.items()}
    verdicts = claims({name: [path for _, path in r] for name, r in runs.items()}, dict(TABLE1_METHODS))
    out.mkdir(parents=True, exist_ok=True)
    md = out / "table1.md"
    md.write_text(table1_markdown(summaries, notes, verdicts, condition))
    (out / "table1_headline.md").write_text(headline_markdown(md.read_text()))
    (out / "table1_social.md").write_text(table1_social_markdown(summaries))
    with (out / "table1.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "source", "seeds", "interval", *TABLE1_KEYS, *(f"{k}_spread" for k in TABLE1_KEYS)])
        for name, _ in TABLE1_METHODS:
            if name in summaries:
                s = summaries[name]
                spreads = [s["spread"].get(k) for k in TABLE1_KEYS]
                w.writerow([name, "sgnav", s["seeds"], s["kind"], *(s["value"][k] for k in TABLE1_KEYS), *spreads])
            if name in PAPER_TABLE1:
                p = PAPER_TABLE1[name]
                means = [p.get(k, (None, None))[0] for k in TABLE1_KEYS]
                w.writerow([name, "paper", "", "paper ±", *means, *(p.get(k, (None, None))[1] for k in TABLE1_KEYS)])
    return md


CROSS_ROOTS = {
    ("circle", "circle"): "table1",
    ("circle", "paper"): "paper",
    ("paper", "paper"): "paper_trained/paper",
    ("paper", "circle"): "paper_trained/circle",
}
"""(trained in, tested in) -> the folder under ``experiments/results`` its Table 1 sweep writes."""
UNTRAINED = ("orca",)
"""Methods without training: one row, whichever root holds their evaluation under a test condition."""


def cross_summaries(results: str | Path, roots: dict[tuple[str, str], str] = CROSS_ROOTS) -> dict:
    """``{(method, trained in): {tested in: table1_summary}}`` from every root under ``results`` that
    exists (``trained in`` is None for :data:`UNTRAINED` methods)."""
    cells: dict[tuple[str, str | None], dict[str, dict]] = {}
    found = False
    for (trained, tested), folder in roots.items():
        root = Path(results) / folder
        if not any(root.glob("*/metrics.json")):
            continue
        found = True
        for method, runs in collect_runs(root, tested).items():
            key = (method, None if method in UNTRAINED else trained)
            cells.setdefault(key, {}).setdefault(tested, table1_summary(runs))
    if not found:
        raise ValueError(f"no evaluations under {results}/{{{','.join(roots.values())}}}: run the Table 1 sweeps first")
    return cells


def _success(s: dict) -> tuple[float, object]:
    """A summary's success % and its spread (std, or the 95% interval flipped from the failures')."""
    sp = s["spread"].get("failures")
    if sp is not None and s["kind"] != "std":
        sp = (100 - sp[1], 100 - sp[0])
    return 100 - s["value"]["failures"], sp


def _cross_cell(s: dict | None, key: str, digits: int) -> str:
    """``key`` (``success`` or a :data:`TABLE1_KEYS` metric) of one summary, with the seeds evaluated."""
    if s is None:
        return "not evaluated"
    v, sp = _success(s) if key == "success" else (s["value"][key], s["spread"].get(key))
    if v is None:
        return "n/a"
    return _fmt(v, sp, s["kind"], digits) + f" ({s['seeds']})"


def cross_markdown(cells: dict, conditions: tuple[str, ...] = ("circle", "paper")) -> str:
    """Each method trained under one condition and tested under each: success % and time to goal (s)."""
    head = "| method | trained in | " + " | ".join(
        f"success % / time to goal (s), tested on {condition_label(c)}" for c in conditions
    )
    lines = [head + " |", "|---" * (2 + len(conditions)) + "|"]
    sets = {s["episodes"] for tested in cells.values() for s in tested.values()}
    if len(sets) != 1:
        raise ValueError(f"the cross table's cells were evaluated on different episode sets {sorted(sets)}")
    episodes, first = sets.pop()
    order = [name for name, _ in TABLE1_METHODS] + sorted({m for m, _ in cells} - set(dict(TABLE1_METHODS)))
    for method in order:
        for trained in (None, *conditions):
            tested = cells.get((method, trained))
            if tested is None:
                continue
            row = [
                dict(TABLE1_METHODS).get(method, method),
                "not trained" if trained is None else condition_label(trained),
            ]
            for c in conditions:
                s = tested.get(c)
                row.append(f"{_cross_cell(s, 'success', 1)} / {_cross_cell(s, 'time_avg', 2)}")
            lines.append("| " + " | ".join(row) + " |")
    return (
        f"# Each method across conditions: circle crossing, 5 humans, {episodes} test episodes per evaluation "
        f"(scenario seeds {first}..{first + episodes - 1})\n\n"
        + "\n".join(lines)
        + "\n\n(n): training seeds evaluated; ± : sample standard deviation over them; [lo, hi]: 95% percentile "
        "bootstrap over the episodes of one seed. Time to goal: successful episodes. The diagonal cells "
        "(trained and tested under the same condition) are Table 1's rows under each condition.\n"
    )


def cross_table(results: str | Path, out: str | Path) -> Path:
    """Write ``out/cross.md`` and ``out/cross.csv`` from the Table 1 sweeps' folders under ``results``."""
    out = Path(out)
    cells = cross_summaries(results)
    md = out / "cross.md"
    md.write_text(cross_markdown(cells))
    with (out / "cross.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "method",
                "trained_in",
                "tested_in",
                "seeds",
                "interval",
                "success",
                "success_spread",
                "time_avg",
                "time_avg_spread",
            ]
        )
        for (method, trained), tested in cells.items():
            for condition, s in tested.items():
                w.writerow(
                    [
                        method,
                        trained or "",
                        condition,
                        s["seeds"],
                        s["kind"],
                        *_success(s),
                        s["value"]["time_avg"],
                        s["spread"].get("time_avg"),
                    ]
                )
    return md
