"""The configuration reference: every key of every config group, its type, what is allowed, its unit and its
default in each YAML option, rendered as Markdown from the schemas (``sgnav.config.schema``) and ``conf/``.

The documentation site builds its configuration page with :func:`reference_markdown`, so the page cannot
drift from the code; descriptions are the YAML files' own comments.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from omegaconf import OmegaConf

from sgnav.config.check import Bounds, fmt
from sgnav.config.schema import (
    BenchConfig,
    BridgeConfig,
    EnvSchema,
    EvalConfig,
    LoggerSchema,
    PolicySchema,
    TrainConfig,
)

HYDRA_KEYS = ("defaults", "hydra")
"""Top-level YAML keys that are Hydra's (the defaults list, Hydra's own settings), not sgnav's config."""


@dataclass(frozen=True)
class Section:
    """One table of the reference: the YAML files that fill a schema, and the key prefix on the command line."""

    title: str
    schema: type
    files: tuple[str, ...]  # relative to conf/; several files: one default column per option
    prefix: str = ""
    skip: tuple[str, ...] = ()  # fields documented in their own section (the config groups)
    intro: str = ""


def group(name: str, schema: type, options: tuple[str, ...], what: str, note: str = "") -> Section:
    """The section of config group ``name`` (``conf/<name>/<option>.yaml``, one default column per option)."""
    intro = f"{what} (`conf/{name}/`); pick an option with `{name}=NAME`; every option has the same keys{note}."
    return Section(name, schema, tuple(f"{name}/{o}.yaml" for o in options), f"{name}.", intro=intro)


SECTIONS = (
    group("env", EnvSchema, ("circle_crossing", "square_crossing", "paper"), "The simulated task"),
    group(
        "policy",
        PolicySchema,
        ("orca", "linear", "lm_sarl", "sarl", "sg_hdrl_l", "sg_hdrl"),
        "The robot's policy",
        " (null where a policy does not read the key)",
    ),
    group("logger", LoggerSchema, ("csv", "wandb", "none"), "Training logs"),
    Section(
        "train (`python -m sgnav.train`)",
        TrainConfig,
        ("config.yaml",),
        skip=("env", "policy", "logger"),
        intro="`conf/config.yaml`. `experiment=paper` (`conf/experiment/paper.yaml`) sets the paper's "
        "hyper-parameters: its column gives the keys it changes.",
    ),
    Section(
        "eval (`python -m sgnav.eval`)",
        EvalConfig,
        ("eval.yaml",),
        skip=("env", "policy"),
        intro="`conf/eval.yaml`; the Table 1 sweeps (`experiments/sweeps/`) add `table1`.",
    ),
    Section("bench (`python -m sgnav.bench`)", BenchConfig, ("bench.yaml",), skip=("env",), intro="`conf/bench.yaml`."),
    Section(
        "bridge (`python -m sgnav.bridge`)",
        BridgeConfig,
        ("bridge.yaml",),
        skip=("env", "policy"),
        intro="`conf/bridge.yaml`: one file for every role and car of a fleet.",
    ),
)
EXPERIMENTS = {"train (`python -m sgnav.train`)": "experiment/paper.yaml"}
LAUNCHERS = ("hydra/launcher/local.yaml", "hydra/launcher/slurm.yaml")


@dataclass(frozen=True)
class Key:
    """One leaf of a schema: its dotted name, type, what is allowed and its unit."""

    name: str
    type: str
    allowed: str
    unit: str


def _strip_optional(hint: Any) -> tuple[Any, bool]:
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else typing.Union[tuple(rest)]), True  # noqa: UP007
    return hint, False


def _type_name(hint: Any) -> str:
    origin = typing.get_origin(hint)
    if origin is Literal:
        return "choice"
    if origin is list:
        return f"list[{_type_name(typing.get_args(hint)[0])}]"
    if origin is dict:
        return f"dict[str, {_type_name(typing.get_args(hint)[1])}]"
    return getattr(hint, "__name__", str(hint))


def _allowed(hint: Any, meta: typing.Mapping[str, Any]) -> str:
    parts = []
    base = hint
    while typing.get_origin(base) in (list, dict):
        base = typing.get_args(base)[-1]
    if typing.get_origin(base) is Literal:
        parts.append(" \\| ".join(f"`{fmt(v)}`" for v in typing.get_args(base)))
    bounds: Bounds | None = meta.get("bounds")
    if bounds is not None:
        limits = ((">", bounds.gt), (">=", bounds.ge), ("<", bounds.lt), ("<=", bounds.le))
        parts += [f"{op} {_number(b)}" for op, b in limits if b is not None]
    if meta.get("pattern"):
        parts.append(f"matches `{meta['pattern']}`")
    if meta.get("nonempty"):
        parts.append("not empty")
    return ", ".join(parts)


def _number(b: float) -> str:
    return str(int(b)) if float(b).is_integer() else f"{b:g}"


def schema_keys(schema: type, prefix: str = "", skip: tuple[str, ...] = ()) -> Iterator[Key]:
    """Every leaf key of ``schema`` (nested schemas flattened to dotted names), in declaration order."""
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        if f.name in skip:
            continue
        hint, optional = _strip_optional(hints[f.name])
        if dataclasses.is_dataclass(hint):
            if optional:  # the section itself may be null (a policy that does not read it)
                yield Key(f"{prefix}{f.name}", "section or null", "", "")
            yield from schema_keys(hint, f"{prefix}{f.name}.")
            continue
        bounds = f.metadata.get("bounds")
        type_name = _type_name(hint) + (" or null" if optional else "")
        yield Key(f"{prefix}{f.name}", type_name, _allowed(hint, f.metadata), bounds.unit if bounds else "")


def yaml_comments(path: Path) -> dict[str, str]:
    """The comment of each dotted key of a YAML file: the one on its line, else the comment lines just above it
    (but the file's header, above its first key)."""
    comments: dict[str, str] = {}
    stack: list[tuple[int, str]] = []
    above: list[str] = []
    seen_key = False
    for line in path.read_text().splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            above.append(stripped.lstrip("# ").rstrip())
            continue
        match = re.match(r"^(\s*)([A-Za-z_][\w]*)\s*:(.*)$", line)
        if not match or stripped.startswith("-"):
            above = []
            continue
        indent, key, rest = len(match[1]), match[2], match[3]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        dotted = ".".join([k for _, k in stack] + [key])
        inline = rest.split(" #", 1)[1].strip() if " #" in rest else ""
        if inline or (above and seen_key):  # the block above the first key is the file's header
            comments[dotted] = inline or " ".join(above)
        stack.append((indent, key))
        seen_key = True
        above = []
    return comments


def yaml_leaves(node: Any, prefix: str = "") -> dict[str, Any]:
    """The leaves of a loaded YAML mapping as dotted keys (lists and flow mappings of leaves stay whole)."""
    out: dict[str, Any] = {}
    for key, value in node.items():
        if not prefix and key in HYDRA_KEYS:
            continue
        if isinstance(value, dict):
            out |= yaml_leaves(value, f"{prefix}{key}.")
        else:
            out[f"{prefix}{key}"] = value
    return out


def load_yaml(path: Path) -> dict[str, Any]:
    """A conf file's leaves, interpolations left as written (``${...}``); an option whose defaults list names
    another option of its group (``env/paper.yaml``: ``circle_crossing``) starts from that option's leaves."""
    raw = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    leaves: dict[str, Any] = {}
    for entry in raw.get("defaults") or ():
        sibling = path.with_name(f"{entry}.yaml") if isinstance(entry, str) and entry != "_self_" else None
        if sibling is not None and sibling.is_file():
            leaves |= load_yaml(sibling)
    return leaves | yaml_leaves(raw)


def _cell(value: Any) -> str:
    if isinstance(value, list):
        return "`[" + ", ".join(fmt(v).strip("'") for v in value) + "]`"
    text = fmt(value).strip("'") if value is not None else "null"
    return f"`{text}`" if text else "`''`"


def _text(comment: str) -> str:
    """A YAML comment as a table cell: Markdown's table and HTML characters escaped."""
    return comment.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")


def _parents(name: str) -> Iterator[str]:
    parts = name.split(".")
    return (".".join(parts[:i]) for i in range(1, len(parts)))


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(c.replace("\n", " ") for c in cells) + " |"


def section_markdown(section: Section, conf_dir: Path) -> str:
    """One section of the reference: its keys, types, allowed values, units, defaults and descriptions."""
    files = [conf_dir / f for f in section.files]
    values = [load_yaml(f) for f in files]
    comments: dict[str, str] = {}
    for f in files:
        comments = yaml_comments(f) | comments
    experiment = EXPERIMENTS.get(section.title)
    columns = [f.stem for f in files] if len(files) > 1 else ["default"]
    if experiment:
        values.append(load_yaml(conf_dir / experiment))
        columns.append(f"`experiment={Path(experiment).stem}`")
    lines = [f"## {section.title}", "", section.intro, ""]
    lines += [_row(["key", "type", "allowed", "unit", *columns, "description"])]
    lines += ["|" + "---|" * (5 + len(columns))]
    for key in schema_keys(section.schema, skip=section.skip):
        cells = []
        for i, v in enumerate(values):
            if key.name in v:
                cells.append(_cell(v[key.name]))
            elif key.type == "section or null" and any(k.startswith(key.name + ".") for k in v):
                cells.append("(section)")
            elif any(v.get(parent, "") is None for parent in _parents(key.name)):
                cells.append("")  # its section is null in this option
            else:
                cells.append("" if experiment and i == len(values) - 1 else "(not set)")
        parent = key.name.rpartition(".")[0]
        desc = _text(comments.get(key.name) or comments.get(parent, ""))  # flow maps: their line's comment
        lines.append(_row([f"`{section.prefix}{key.name}`", key.type, key.allowed, key.unit, *cells, desc]))
    return "\n".join(lines) + "\n"


def launchers_markdown(conf_dir: Path) -> str:
    """The Hydra launchers of the sweeps (``hydra/launcher=local|slurm``): keys and values as shipped."""
    lines = [
        "## Hydra launchers (`hydra/launcher=local|slurm`)",
        "",
        "Hydra's joblib and submitit launchers, as `conf/hydra/launcher/` sets them; any key is overridden as "
        "`hydra.launcher.KEY=VALUE`. They are Hydra's settings, not checked by sgnav's schemas.",
        "",
        _row(["key", "launcher", "value", "description"]),
        "|---|---|---|---|",
    ]
    for name in LAUNCHERS:
        path = conf_dir / name
        comments = yaml_comments(path)
        for key, value in load_yaml(path).items():
            lines.append(_row([f"`hydra.launcher.{key}`", path.stem, _cell(value), _text(comments.get(key, ""))]))
    return "\n".join(lines) + "\n"


def documented_keys(conf_dir: Path) -> set[str]:
    """Every dotted key that the YAML files of ``conf_dir`` set, as a user writes it on the command line."""
    keys: set[str] = set()
    for section in SECTIONS:
        for f in section.files:
            keys |= {section.prefix + k for k in load_yaml(conf_dir / f)}
    for experiment in EXPERIMENTS.values():
        keys |= set(load_yaml(conf_dir / experiment))
    for name in LAUNCHERS:
        keys |= {f"hydra.launcher.{k}" for k in load_yaml(conf_dir / name)}
    return keys


def reference_markdown(conf_dir: Path) -> str:
    """The whole configuration reference page."""
    header = [
        "# Configuration reference",
        "",
        "Generated from `sgnav.config.schema` (types, allowed values, units) and the YAML files under `conf/` "
        "(defaults, and the descriptions from their comments) each time the site is built. Lengths are in m, "
        "speeds in m/s, times in s. Any key is overridden on the command line (`env.num_humans=10`); a value "
        "the schema does not allow stops the run before it starts, naming the key.",
        "",
        "`${...}` is an OmegaConf interpolation, resolved when the config is composed "
        "(`${sgnav_default:A,B}`: A unless it is null, else B).",
        "",
    ]
    body = [section_markdown(s, conf_dir) for s in SECTIONS]
    return "\n".join(header) + "\n" + "\n".join(body) + "\n" + launchers_markdown(conf_dir)
