"""MkDocs hook: the pages, tables and files generated at build time, so the site cannot drift from the code.

- ``reference/configuration.md`` from ``sgnav.config.reference`` (the schemas and ``conf/``);
- the environment's specs table (``<!-- generated: env-specs -->``) from a real ``CrowdNavEnv``;
- the bridge's fault table (``<!-- generated: fault-table -->``) from ``make faults``' JSON lines;
- the realtime soak's tables (``<!-- generated: realtime-soak -->``) from ``make realtime-soak``'s;
- the figures under ``experiments/results/`` as ``assets/results/...`` (pages link them there).

The generated result tables (Table 1, benchmarks, ...) are included with pymdownx.snippets (``--8<--``)
from the repository root.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ("*.png", "*.gif")
SPECS_MARK = "<!-- generated: env-specs -->"
FAULTS_MARK = "<!-- generated: fault-table -->"
SOAK_MARK = "<!-- generated: realtime-soak -->"
FAULTS = ROOT / "experiments" / "results" / "bridge" / "faults.jsonl"
SOAK = ROOT / "experiments" / "results" / "bridge" / "realtime_soak.jsonl"
WIDE_PAGE = "---\nhide:\n  - navigation\n  - toc\n---\n\n"  # Material: the tables get the whole width


def on_files(files: Files, config) -> Files:
    from sgnav.config.reference import reference_markdown

    page = WIDE_PAGE + reference_markdown(ROOT / "conf")
    files.append(File.generated(config, "reference/configuration.md", content=page))
    results = ROOT / "experiments" / "results"
    for pattern in FIGURES:
        for path in sorted(results.rglob(pattern)):
            uri = "assets/results/" + path.relative_to(results).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def env_specs_table(num_humans: int = 5, history: int = 3) -> str:
    """Every spec of a CrowdNavEnv with the history transform: key, kind, shape per env, dtype, values."""
    import torch
    from torchrl.data import Bounded, Categorical
    from torchrl.envs import TransformedEnv

    from sgnav.envs import CrowdNavEnv, human_history

    env = TransformedEnv(CrowdNavEnv(num_envs=2, num_humans=num_humans), human_history(history))
    groups = {
        "observation": env.observation_spec,
        "action": env.full_action_spec,
        "reward": env.full_reward_spec,
        "done": env.full_done_spec,
    }
    lines = [f"| key | spec | shape per env (N = {num_humans}) | dtype | values |", "|---|---|---|---|---|"]
    for group, composite in groups.items():
        for key, spec in composite.items(include_nested=True, leaves_only=True):
            values = ""
            if isinstance(spec, Categorical):
                values = "false / true" if spec.dtype == torch.bool else f"0 .. {spec.space.n - 1}"
            elif isinstance(spec, Bounded):
                values = f"[{spec.space.low.min().item():g}, {spec.space.high.max().item():g}]"
            name = key if isinstance(key, str) else ".".join(key)
            dtype = str(spec.dtype).removeprefix("torch.")
            lines.append(
                f"| `{name}` ({group}) | {type(spec).__name__} | {list(spec.shape[1:])} | {dtype} | {values} |"
            )
    return "\n".join(lines)


def _counters(counters: dict) -> str:
    parts = []
    for name, value in counters.items():
        if isinstance(value, dict):
            parts.append(f"{name}: " + ", ".join(f"{k} {v}" for k, v in value.items()))
        else:
            parts.append(f"{name} {value:g}" if isinstance(value, float) else f"{name} {value}")
    return ("; " if any(isinstance(v, dict) for v in counters.values()) else ", ").join(parts)


def fault_table(path: Path = FAULTS) -> str:
    """One row per fault of ``make faults``: time to a zero command that stays zero, its bound, the slack."""
    import json

    lines = ["| fault | car | to zero (s) | bound (s) | slack (s) | counters |", "|---|---|---|---|---|---|"]
    for line in path.read_text().splitlines():
        row = json.loads(line)
        to_zero, bound = row.get("time_to_zero_s"), row.get("bound_s")
        cells = [row["fault"], row["car"], "" if to_zero is None else f"{to_zero:.3f}"]
        cells += ["" if bound is None else f"{bound:.3f}"]
        cells += ["" if None in (to_zero, bound) else f"{bound - to_zero:.3f}", _counters(row["counters"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def soak_tables(path: Path = SOAK) -> str:
    """``make realtime-soak``: a row per run (outcome, wall time, load), then each fault's worst time to
    zero over the runs and the least slack under its bound."""
    import json

    runs = [json.loads(line) for line in path.read_text().splitlines()]
    lines = ["| run | started (UTC) | commit | passed | failed | skipped | wall (s) | load before / after | failures |"]
    lines.append("|---|---|---|---|---|---|---|---|---|")
    measured: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for run in runs:
        failures = "; ".join(f"`{f['test'].rsplit('.', 1)[-1]}`: {f['message']}" for f in run["failures"])
        load = f"{run['load_1min_before']:.2f} / {run['load_1min_after']:.2f}"
        cells = [run["run"], run["started"].replace("T", " ")[:16], run["commit"][:7], run["passed"], run["failed"]]
        cells += [run["skipped"], f"{run['wall_s']:.0f}", load, failures]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
        for row in run["faults"]:
            if row.get("time_to_zero_s") is not None and row.get("bound_s") is not None:
                measured.setdefault((row["fault"], row["car"]), []).append((row["time_to_zero_s"], row["bound_s"]))
    lines += ["", "| fault | car | rows | worst to zero (s) | bound (s) | least slack (s) |"]
    lines.append("|---|---|---|---|---|---|")
    for (fault, car), rows in measured.items():
        to_zero, bound = max(rows, key=lambda r: r[0] - r[1])
        lines.append(f"| {fault} | {car} | {len(rows)} | {to_zero:.3f} | {bound:.3f} | {bound - to_zero:.3f} |")
    return "\n".join(lines)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if SPECS_MARK in markdown:
        markdown = markdown.replace(SPECS_MARK, env_specs_table())
    if FAULTS_MARK in markdown:
        markdown = markdown.replace(FAULTS_MARK, fault_table())
    if SOAK_MARK in markdown:
        markdown = markdown.replace(SOAK_MARK, soak_tables())
    return markdown
