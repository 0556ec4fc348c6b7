"""MkDocs hook: the pages, tables and files generated at build time, so the site cannot drift from the code.

- ``reference/configuration.md`` from ``sgnav.config.reference`` (the schemas and ``conf/``);
- the environment's specs table (``<!-- generated: env-specs -->``) from a real ``CrowdNavEnv``;
- the bridge's fault table (``<!-- generated: fault-table -->``) from ``make faults``' JSON lines;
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
FAULTS = ROOT / "experiments" / "results" / "bridge" / "faults.jsonl"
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


def on_page_markdown(markdown: str, page, config, files) -> str:
    if SPECS_MARK in markdown:
        markdown = markdown.replace(SPECS_MARK, env_specs_table())
    if FAULTS_MARK in markdown:
        markdown = markdown.replace(FAULTS_MARK, fault_table())
    return markdown
