"""The schema checker on hand-made schemas: types, finiteness, ranges, choices, unknown keys with the
nearest valid key, missing keys, Hydra-runtime interpolations and cross-field rules."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import pytest
from omegaconf import OmegaConf

from sgnav.config.check import ConfigError, find_key, spec, suggest, validate


@dataclass(frozen=True)
class Inner:
    radius: float = spec(gt=0, unit="m")
    sizes: list[int] = spec(ge=1, nonempty=True)

    def rules(self, root):
        if self.radius > 10:
            yield "radius", self.radius, "must be <= 10 m here"


@dataclass(frozen=True)
class Outer:
    count: int = spec(ge=0, le=5)
    mode: Literal["a", "b"] = spec()
    name: str = spec(pattern=r"[a-z]+")
    flag: bool = spec()
    limit: float | None = spec(gt=0)
    inner: Inner = spec()
    out: str = spec()

    def rules(self, root):
        if self.limit is not None and self.limit < self.inner.radius:
            yield "limit", self.limit, f"must be >= inner.radius ({self.inner.radius:g} m)"


GOOD = {
    "count": 3, "mode": "a", "name": "abc", "flag": True, "limit": None, "out": "x",
    "inner": {"radius": 1.5, "sizes": [1, 2]},
}  # fmt: skip


def problems(**changes):
    cfg = OmegaConf.merge(OmegaConf.create(GOOD), OmegaConf.create(changes))
    with pytest.raises(ConfigError) as err:
        validate(cfg, Outer)
    return err.value.problems


def test_a_valid_config_comes_back_typed():
    typed = validate(OmegaConf.create(GOOD), Outer)
    assert typed == Outer(3, "a", "abc", True, None, Inner(1.5, [1, 2]), "x")
    assert isinstance(typed.inner.radius, float)


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"count": 6}, "count = 6: must be >= 0 and <= 5"),
        ({"count": -1}, "count = -1: must be >= 0 and <= 5"),
        ({"count": 2.0}, "count = 2.0: must be an integer"),
        ({"count": True}, "count = true: must be an integer"),
        ({"count": "3"}, "count = '3': must be an integer"),
        ({"mode": "c"}, "mode = 'c': must be one of a, b"),
        ({"name": "Abc"}, "name = 'Abc': must match [a-z]+"),
        ({"flag": 1}, "flag = 1: must be true or false"),
        ({"limit": float("nan")}, "limit = nan: must be a finite number"),
        ({"limit": float("inf")}, "limit = inf: must be a finite number"),
        ({"limit": 0}, "limit = 0: must be > 0"),
        ({"limit": "big"}, "limit = 'big': must be a number"),
        ({"inner": {"radius": -1.0}}, "inner.radius = -1.0: must be > 0 (m)"),
        ({"inner": {"sizes": []}}, "inner.sizes = []: must not be empty"),
        ({"inner": {"sizes": [1, 0]}}, "inner.sizes[1] = 0: must be >= 1"),
        ({"inner": {"sizes": 3}}, "inner.sizes = 3: must be a list of an integer"),
        ({"inner": 3}, "inner = 3: must be a section of keys"),
        ({"out": None}, "out = null: must be set (a string)"),
        ({"inner": {"radius": 12.0}}, "inner.radius = 12.0: must be <= 10 m here"),
        ({"limit": 1.0}, "limit = 1.0: must be >= inner.radius (1.5 m)"),
    ],
)
def test_each_bad_value_is_named_with_what_is_allowed(changes, expected):
    assert problems(**changes) == [expected]


def test_every_problem_is_listed_at_once_and_rules_wait_for_valid_fields():
    found = problems(count=9, mode="z", limit=1.0, inner={"radius": -2.0})
    # limit < radius is not reported while radius itself is invalid
    assert found == ["count = 9: must be >= 0 and <= 5", "mode = 'z': must be one of a, b",
                     "inner.radius = -2.0: must be > 0 (m)"]  # fmt: skip


def test_unknown_and_missing_keys():
    cfg = OmegaConf.create({**GOOD, "cuont": 1, "inner": {"radius": 1.0, "sizes": [1], "raduis": 2}})
    del cfg["flag"]
    with pytest.raises(ConfigError) as err:
        validate(cfg, Outer)
    assert err.value.problems == [
        "cuont: unknown key; did you mean 'count'?",
        "flag: missing (every option of this group sets it)",
        "inner.raduis: unknown key; did you mean 'inner.radius'?",
    ]
    assert "invalid config (3 problems)" in str(err.value)


def test_suggestions_and_key_lookup():
    assert suggest("inner.sizse", Outer) == "; did you mean 'inner.sizes'?"
    assert suggest("radius", Outer) == "; did you mean 'inner.radius'?"  # typed under the wrong section
    assert suggest("zzz", Outer) == ""
    assert suggest("raduis", Inner, "env.") == "; did you mean 'env.radius'?"
    assert find_key("inner.radius", Outer) and find_key("inner", Outer)
    assert not find_key("inner.radius.x", Outer) and not find_key("nope", Outer)


def test_hydra_runtime_interpolations_are_left_to_hydra_and_broken_ones_named():
    cfg = OmegaConf.create({**GOOD, "out": "${hydra:runtime.output_dir}"})
    assert validate(cfg, Outer).out == "${hydra:runtime.output_dir}"
    assert problems(out="${nowhere}")[0].startswith("out: cannot be resolved (InterpolationKeyError")


def test_a_path_prefix_names_keys_from_the_root():
    with pytest.raises(ConfigError) as err:
        validate(OmegaConf.create({"radius": 0, "sizes": [1], "szes": 1}), Inner, path="x.")
    assert err.value.problems == ["x.szes: unknown key; did you mean 'x.sizes'?", "x.radius = 0: must be > 0 (m)"]
