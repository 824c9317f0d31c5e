"""The package's layers: each module imports only from its own layer or below, never upward.

Layers, bottom to top (``docs/architecture.md``)::

    base (errors, config, lazy, frozen, messages, io) → world → vehicle → sensors → control → avoidance
    → mission → sim → metrics → sysid → report → app, results → experiments → api → cli

Every ``from … import`` counts, also inside functions and under ``TYPE_CHECKING`` (a deferred
import is still a dependency). The checker is tested on a planted upward import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import sprayavoid

LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "config", "lazy", "frozen", "messages", "io"),
    ("world",),
    ("vehicle",),
    ("sensors",),
    ("control",),
    ("avoidance",),
    ("mission",),
    ("sim",),
    ("metrics",),
    ("sysid",),
    ("report",),
    ("app", "results"),
    ("experiments",),
    ("api",),
    ("cli",),
)
#: modules allowed anywhere: the package's own ``__init__`` (lazy exports by name only)
FREE = {"__init__", "__main__"}


def _unit(parts: list[str]) -> str:
    """The layer unit of a module path inside the package: its top-level package or module."""
    return parts[0]


def upward_imports(root: Path, layers=LAYERS) -> list[str]:
    """Every import in the package at ``root`` of a unit in a higher layer than the importer's."""
    rank = {u: i for i, layer in enumerate(layers) for u in layer}
    bad = []
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root).with_suffix("").parts
        unit = _unit(list(rel))
        if unit in FREE:
            continue
        if unit not in rank:
            bad.append(f"{'/'.join(rel)}: in no layer")
            continue
        pkg = list(rel[:-1])  # the package the module is in (relative imports start there)
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = pkg[: len(pkg) - (node.level - 1)] if node.level - 1 <= len(pkg) else []
                target = base + (node.module.split(".") if node.module else [])
                # "from .. import x" at the top: each x is a unit of its own
                names = [target] if target else [[a.name] for a in node.names]
                for t in names:
                    u = _unit(t)
                    if u in FREE or u == unit:
                        continue
                    if u in rank and rank[u] > rank[unit]:
                        bad.append(f"{'/'.join(rel)}:{node.lineno} imports {'.'.join(t)} (layer {rank[u]} > {rank[unit]})")
            elif isinstance(node, ast.Import | ast.ImportFrom) and not getattr(node, "level", 0):
                mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                for m in mods:
                    parts = m.split(".")
                    if parts[0] == root.name and len(parts) > 1:
                        u = parts[1]
                        if u != unit and u in rank and rank[u] > rank[unit]:
                            bad.append(f"{'/'.join(rel)}:{node.lineno} imports {m} (layer {rank[u]} > {rank[unit]})")
    return bad


def test_no_module_imports_upward():
    root = Path(sprayavoid.__file__).parent
    assert upward_imports(root) == []


def test_every_package_unit_is_in_a_layer():
    root = Path(sprayavoid.__file__).parent
    units = {p.name if p.is_dir() else p.stem for p in root.iterdir()
             if (p.is_dir() and (p / "__init__.py").exists()) or p.suffix == ".py"}
    placed = {u for layer in LAYERS for u in layer} | FREE
    assert units <= placed, sorted(units - placed)


@pytest.mark.parametrize("planted", [
    "from ..app.run import run_scenario\n",                 # domain → application
    "def f():\n    from ..cli import main\n",               # deferred, still upward
    "import sprayavoid.report.figures\n",                   # absolute
])
def test_the_checker_catches_a_planted_upward_import(tmp_path, planted):
    pkg = tmp_path / "sprayavoid"
    for unit in ("world", "app", "cli", "report"):
        (pkg / unit).mkdir(parents=True)
        (pkg / unit / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "app" / "run.py").write_text("from ..world import x\n")  # downward: fine
    assert upward_imports(pkg) == []
    (pkg / "world" / "bad.py").write_text(planted)
    found = upward_imports(pkg)
    assert len(found) == 1 and found[0].startswith("world/bad:")
