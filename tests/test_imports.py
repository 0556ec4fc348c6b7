"""The package's imports follow the data flow: no two modules, nor two subpackages, import each other."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def module_imports() -> dict[str, set[str]]:
    """Each sgnav module and the sgnav modules it imports anywhere (function-level imports included)."""
    modules = {}
    for path in SRC.rglob("*.py"):
        name = ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
        modules[name] = path
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("sgnav"):
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    graph[name].add(full if full in modules else node.module)
            elif isinstance(node, ast.Import):
                graph[name] |= {a.name for a in node.names if a.name in modules}
    return graph


def subpackage(module: str) -> str:
    return ".".join(module.split(".")[:2])


def test_no_two_modules_or_subpackages_import_each_other():
    graph = module_imports()
    assert graph["sgnav.config.schema"] and "sgnav.sim.config" in graph["sgnav.config.schema"]
    pairs = {tuple(sorted((a, b))) for a in graph for b in graph[a] if a != b and a in graph.get(b, ())}
    assert not pairs, f"modules importing each other: {sorted(pairs)}"
    packages: dict[str, set[str]] = {}
    for a, targets in graph.items():
        packages.setdefault(subpackage(a), set()).update(
            subpackage(b) for b in targets if subpackage(b) != subpackage(a)
        )
    cycles = {tuple(sorted((a, b))) for a in packages for b in packages[a] if a in packages.get(b, ())}
    assert not cycles, f"subpackages importing each other: {sorted(cycles)}"
