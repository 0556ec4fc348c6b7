"""The README is a landing page: short, its headline table the generated one, its links alive."""

from __future__ import annotations

import re
from pathlib import Path

from sgnav.eval.tables import headline_markdown

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_headline_table_is_the_generated_one():
    generated = (ROOT / "experiments/results/table1_headline.md").read_text()
    assert generated == headline_markdown((ROOT / "experiments/results/table1.md").read_text())
    assert generated in README, "README's headline table differs from experiments/results/table1_headline.md"


def test_short_with_links_that_resolve():
    assert len(README.splitlines()) <= 250
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if not re.match(r"[a-z]+://", t)]
    assert len(local) > 10
    assert [t for t in local if not (ROOT / t).exists()] == []
