"""Check a composed OmegaConf config against a dataclass schema: types, finiteness, ranges, choices and
unknown keys, then each schema's cross-field rules. Every problem becomes one line of one ``ConfigError``
that names the key, the value and what is allowed.

A schema is a dataclass whose fields carry their constraints in ``metadata`` (see :func:`spec`); a field's
type is ``bool``, ``int``, ``float``, ``str``, a ``Literal``, ``list[...]``, ``dict[str, ...]`` (its keys
must match the field's ``pattern``), another schema, or ``X | None``.
A schema may define ``rules(self, root)``, yielding ``(key, value, allowed)`` for each broken cross-field
rule once every field of its subtree is valid (``root`` is the whole validated config).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Literal, Union

from omegaconf import DictConfig, ListConfig, OmegaConf

HYDRA_RUNTIME = re.compile(r"\$\{hydra:")
"""Interpolations Hydra resolves only once a job runs (e.g. ``${hydra:runtime.output_dir}``)."""


class ConfigError(ValueError):
    """A config that must not run; ``problems`` holds one ``key = value: allowed`` line per fault."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        lines = "\n".join(f"  {p}" for p in problems)
        super().__init__(f"invalid config ({len(problems)} problem{'s' * (len(problems) > 1)}):\n{lines}")


@dataclass(frozen=True)
class Bounds:
    """Allowed range of a number (or of each number of a list); ``unit`` is named in errors."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    unit: str = ""

    def violated(self, v: float) -> str | None:
        """What is allowed, when ``v`` breaks the bounds; None when it is inside."""
        ok = (
            (self.gt is None or v > self.gt)
            and (self.ge is None or v >= self.ge)
            and (self.lt is None or v < self.lt)
            and (self.le is None or v <= self.le)
        )
        return None if ok else self.describe()

    def describe(self) -> str:
        limits = ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le))
        text = " and ".join(f"{op} {b:g}" if isinstance(b, float) else f"{op} {b}" for op, b in limits if b is not None)
        return f"must be {text}" + (f" ({self.unit})" if self.unit else "")


def spec(
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
    nonempty: bool = False,
    pattern: str | None = None,
) -> Any:
    """A schema field: its bounds (for a number, or every number of a list), a list that must not be empty,
    or a regular expression a string must match in full."""
    return field(metadata={"bounds": Bounds(gt, ge, lt, le, unit), "nonempty": nonempty, "pattern": pattern})


def fmt(value: object) -> str:
    """A value as the user typed it on the command line."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return repr(value)
    return str(value)


def leaf_keys(schema: type, prefix: str = "") -> list[str]:
    """Every dotted key of ``schema`` (sections and leaves), for suggestions."""
    keys = []
    for f in dataclasses.fields(schema):
        key = f"{prefix}{f.name}"
        keys.append(key)
        sub = _schema_of(_hints(schema)[f.name])
        if sub is not None:
            keys += leaf_keys(sub, key + ".")
    return keys


def suggest(key: str, schema: type, prefix: str = "") -> str:
    """``; did you mean 'x'?`` for the valid key of ``schema`` closest to ``key``, or ``""``: a sibling
    whose name is close, else a key of that very name elsewhere (typed under the wrong section); the
    suggestion is written with ``prefix`` in front."""
    candidates = leaf_keys(schema)
    parent, _, leaf = key.rpartition(".")
    siblings = {c.rpartition(".")[2]: c for c in candidates if c.rpartition(".")[0] == parent}
    close = [siblings[m] for m in difflib.get_close_matches(leaf, list(siblings), n=1, cutoff=0.6)]
    if not close:
        by_leaf = {c.rpartition(".")[2]: c for c in candidates}
        close = [by_leaf[m] for m in difflib.get_close_matches(leaf, list(by_leaf), n=1, cutoff=0.85)]
    return f"; did you mean {prefix + close[0]!r}?" if close else ""


def find_key(key: str, schema: type) -> bool:
    """Whether dotted ``key`` names a field of ``schema`` (a section or a leaf)."""
    node: type | None = schema
    for part in key.split("."):
        if node is None:
            return False
        names = {f.name for f in dataclasses.fields(node)}
        if part not in names:
            return False
        node = _schema_of(_hints(node)[part])
    return True


def validate(cfg: DictConfig, schema: type, *, path: str = "", skip: tuple[str, ...] = ("hydra",)) -> Any:
    """``cfg`` as an instance of ``schema`` when it is valid; otherwise raise :class:`ConfigError` listing
    every problem. ``path`` prefixes the keys named in errors (e.g. ``"env."`` for an env group alone);
    top-level keys in ``skip`` are not checked (Hydra's own node)."""
    checker = _Checker(schema, path)
    typed = checker.node(cfg, schema, path, skip)
    if not checker.problems:
        checker.rules(typed, typed, path)
    if checker.problems:
        raise ConfigError(checker.problems)
    return typed


def _hints(schema: type) -> dict[str, Any]:
    return typing.get_type_hints(schema)


def _optional(tp: Any) -> tuple[bool, Any]:
    if typing.get_origin(tp) in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(args) < len(typing.get_args(tp)):
            return True, args[0]
    return False, tp


def _schema_of(tp: Any) -> type | None:
    _, inner = _optional(tp)
    return inner if dataclasses.is_dataclass(inner) else None


def _plain(value: Any) -> Any:
    if isinstance(value, (DictConfig, ListConfig)):
        return OmegaConf.to_container(value, resolve=False)
    return value


def _type_name(tp: Any) -> str:
    _, tp = _optional(tp)
    if typing.get_origin(tp) is Literal:
        return "one of " + ", ".join(map(str, typing.get_args(tp)))
    if typing.get_origin(tp) is list:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    if typing.get_origin(tp) is dict:
        return f"a mapping to {_type_name(typing.get_args(tp)[1])}"
    if dataclasses.is_dataclass(tp):
        return "a section of keys"
    return {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(tp, str(tp))


class _Checker:
    """One validation pass: the root schema (where suggestions look) and the problems found so far."""

    def __init__(self, root: type, prefix: str) -> None:
        self.root = root
        self.prefix = prefix
        self.problems: list[str] = []

    def node(self, node: Any, schema: type, path: str, skip: tuple[str, ...] = ()) -> Any:
        if not isinstance(node, DictConfig):
            self.problems.append(f"{path.rstrip('.')} = {fmt(_plain(node))}: must be a section of keys")
            return None
        hints = _hints(schema)
        fields = {f.name: f for f in dataclasses.fields(schema)}
        for key in node.keys():
            if key not in skip and key not in fields:
                hint = suggest(f"{path}{key}"[len(self.prefix) :], self.root, self.prefix)
                self.problems.append(f"{path}{key}: unknown key{hint}")
        values = {}
        for name, f in fields.items():
            key = f"{path}{name}"
            if name not in node:
                if f.default is dataclasses.MISSING:
                    self.problems.append(f"{key}: missing (every option of this group sets it)")
                else:
                    values[name] = f.default
                continue
            raw = node._get_node(name)
            if raw is not None and raw._is_interpolation() and HYDRA_RUNTIME.search(str(raw._value())):
                values[name] = str(raw._value())  # Hydra fills it in when the job starts
                continue
            try:
                value = node[name]
            except Exception as err:  # OmegaConf raises several types for a broken interpolation
                first = str(err).splitlines()[0]
                self.problems.append(f"{key}: cannot be resolved ({type(err).__name__}: {first})")
                continue
            values[name] = self.value(value, hints[name], f.metadata, key)
        if len(values) < len(fields):
            return None
        return schema(**values)

    def value(self, value: Any, tp: Any, meta: Any, key: str) -> Any:
        optional, tp = _optional(tp)
        bad = f"{key} = {fmt(_plain(value))}: "
        if value is None:
            if not optional:
                self.problems.append(f"{key} = null: must be set ({_type_name(tp)})")
            return None
        origin = typing.get_origin(tp)
        if dataclasses.is_dataclass(tp):
            return self.node(value, tp, key + ".")
        if origin is list:
            if not isinstance(value, (ListConfig, list)):
                self.problems.append(bad + f"must be {_type_name(tp)}")
                return None
            if meta.get("nonempty") and len(value) == 0:
                self.problems.append(bad + "must not be empty")
            (item,) = typing.get_args(tp)
            return [self.value(v, item, meta, f"{key}[{i}]") for i, v in enumerate(value)]
        if origin is dict:
            if not isinstance(value, (DictConfig, dict)):
                self.problems.append(bad + f"must be {_type_name(tp)}")
                return None
            _, item = typing.get_args(tp)
            out = {}
            for name in value:
                if meta.get("pattern") and not re.fullmatch(meta["pattern"], str(name)):
                    self.problems.append(f"{key}.{name}: key must match {meta['pattern']}")
                out[str(name)] = self.value(value[name], item, {}, f"{key}.{name}")
            return out
        if origin is Literal:
            choices = typing.get_args(tp)
            if isinstance(value, bool) or value not in choices:
                self.problems.append(bad + f"must be one of {', '.join(map(str, choices))}")
            return value
        if tp is bool:
            if not isinstance(value, bool):
                self.problems.append(bad + "must be true or false")
            return value
        if tp is str:
            if not isinstance(value, str):
                self.problems.append(bad + "must be a string")
            elif meta.get("pattern") and not re.fullmatch(meta["pattern"], value):
                self.problems.append(bad + f"must match {meta['pattern']}")
            return value
        if tp is Any:
            return _plain(value)
        if tp is int:
            if isinstance(value, bool) or not isinstance(value, int):
                self.problems.append(bad + "must be an integer")
                return value
        elif tp is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.problems.append(bad + "must be a number")
                return value
            if not math.isfinite(value):
                self.problems.append(bad + "must be a finite number")
                return value
            value = float(value)
        else:
            raise TypeError(f"schema type {tp!r} of {key} is not supported")
        bounds = meta.get("bounds")
        allowed = bounds.violated(value) if bounds is not None else None
        if allowed:
            self.problems.append(bad + allowed)
        return value

    def rules(self, obj: Any, root: Any, path: str) -> None:
        if not dataclasses.is_dataclass(obj):
            return
        before = len(self.problems)
        for f in dataclasses.fields(obj):
            child = getattr(obj, f.name)
            if isinstance(child, list):
                for i, item in enumerate(child):
                    self.rules(item, root, f"{path}{f.name}[{i}].")
            elif isinstance(child, dict):
                for name, item in child.items():
                    self.rules(item, root, f"{path}{f.name}.{name}.")
            else:
                self.rules(child, root, f"{path}{f.name}.")
        if hasattr(obj, "rules") and len(self.problems) == before:  # a node's rules trust its subtree
            for key, value, allowed in obj.rules(root):
                self.problems.append(f"{path}{key} = {fmt(value)}: {allowed}")
