"""Dependencies point one way: no package imports one that builds on it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "gustwing"

# package -> packages it must never import (they are built on it)
ABOVE = {
    "signals": {
        "gusts",
        "simulate",
        "aero",
        "analysis",
        "sweep",
        "experiments",
        "cli",
        "models",
        "control",
    },
    "gusts": {"simulate", "sweep", "experiments", "cli"},
    "bondgraph": {
        "models",
        "gusts",
        "simulate",
        "aero",
        "analysis",
        "sweep",
        "experiments",
        "cli",
        "control",
        "fmi",
    },
    "sweep": {"cli"},
    "models": {"flight", "simulate", "sweep", "experiments", "cli", "control"},
    "flight": {"sweep", "experiments", "cli", "control"},
    "control": {"sweep", "experiments", "cli", "fmi"},
    "fmi": {"sweep", "experiments", "cli", "control", "flight"},
    "simulate": {"sweep", "experiments", "cli"},
}


def _imports(path: Path) -> set[str]:
    """The gustwing packages that a module imports (relative imports resolved)."""
    rel = path.relative_to(SRC).parts
    here = list(rel[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)] if node.level > 1 else here
                parts = [*base, *(node.module or "").split(".")] if node.module else base
                names = [parts] if node.module else [[*base, a.name] for a in node.names]
            elif (node.module or "").startswith("gustwing."):
                names = [node.module.split(".")[1:]]
            else:
                continue
            out.update(p[0] for p in names if p and p[0])
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[1] for a in node.names if a.name.startswith("gustwing."))
    return out


@pytest.mark.parametrize("package", sorted(ABOVE))
def test_no_import_of_a_package_above(package: str) -> None:
    bad = {}
    for path in sorted((SRC / package).rglob("*.py")):
        hits = _imports(path) & ABOVE[package]
        if hits:
            bad[str(path.relative_to(SRC))] = sorted(hits)
    assert not bad, f"{package} imports packages built on it: {bad}"


def test_the_checker_sees_a_relative_import(tmp_path) -> None:
    # simulate/_signals.py imports gusts (allowed: simulate is above gusts)
    assert "gusts" in _imports(SRC / "simulate" / "_signals.py")
    assert "signals" in _imports(SRC / "gusts" / "_spec.py")
