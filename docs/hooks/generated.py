"""MkDocs hook: the pages and files generated at build time, so the site cannot drift from the code.

- ``reference/configuration.md`` from ``sgnav.config.reference`` (the schemas and ``conf/``);
- the figures under ``experiments/results/`` as ``assets/results/...`` (pages link them there);
- ``*.md`` includes of generated tables go through pymdownx.snippets (``--8<--``) from the repository root.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ("*.png", "*.gif")


def on_files(files: Files, config) -> Files:
    from sgnav.config.reference import reference_markdown

    files.append(File.generated(config, "reference/configuration.md", content=reference_markdown(ROOT / "conf")))
    results = ROOT / "experiments" / "results"
    for pattern in FIGURES:
        for path in sorted(results.rglob(pattern)):
            uri = "assets/results/" + path.relative_to(results).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files
