"""The generated configuration reference: every key that conf/ sets is documented, with its schema's type,
range, unit and the YAML's defaults; a key the schema lacks would fail here before it reached the site."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sgnav._conf import CONF_DIR
from sgnav.config.reference import documented_keys, load_yaml, reference_markdown, schema_keys, yaml_comments
from sgnav.config.schema import EnvSchema

CONF = Path(CONF_DIR)


@pytest.fixture(scope="module")
def rows() -> dict[str, list[str]]:
    """Each table row of the reference by its key: the cells after the key."""
    out = {}
    for line in reference_markdown(CONF).splitlines():
        match = re.match(r"^\| `([^`]+)` \| (.*) \|$", line)
        if match:
            out.setdefault(match[1], match[2].split(" | "))
    return out


def test_every_key_in_conf_appears_in_the_reference(rows):
    keys = documented_keys(CONF)
    assert len(keys) > 150  # env, policy, logger, train, eval, bench, bridge and the launchers
    assert sorted(keys - set(rows)) == []


def test_rows_carry_type_range_unit_and_each_options_default(rows):
    kind, allowed, unit, circle, square, paper, _ = rows["env.time_step"]
    assert (kind, allowed, unit, circle, square, paper) == ("float", "> 0", "s", "`0.25`", "`0.25`", "`0.25`")
    assert rows["env.diversity.mode"][1] == "`'none'` \\| `'uniform'` \\| `'gaussian'`"
    assert rows["env.diversity.mode"][3:6] == ["`none`", "`none`", "`gaussian`"]  # paper.yaml over its base
    gamma_l = rows["policy.gamma_l"]
    assert gamma_l[3:9] == ["`null`", "`null`", "`null`", "`null`", "`0.974`", "`0.9`"]
    assert rows["train.lr"][3:5] == ["`0.0002`", "`1e-05`"]  # the default and experiment=paper's
    assert rows["seed"][1] == ">= 0, <= 4294967295"
    assert rows["train.val_episodes"][-1].startswith("validation scenario seeds")  # the YAML's own comment
    assert rows["hydra.launcher.timeout_min"][:2] == ["slurm", "`120`"]


def test_sections_flatten_and_comments_follow_nesting(tmp_path):
    names = [k.name for k in schema_keys(EnvSchema)]
    assert names[:2] == ["scenario", "condition"] and "diversity.radius.high" in names and "reward" not in names
    conf = tmp_path / "x.yaml"
    conf.write_text("# header\nouter:\n  # above\n  inner: 1\n  other: 2   # inline\n# block\nplain: 3\n")
    assert yaml_comments(conf) == {"outer.inner": "above", "outer.other": "inline", "plain": "block"}
    assert load_yaml(conf) == {"outer.inner": 1, "outer.other": 2, "plain": 3}
