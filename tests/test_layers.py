"""The package's layers: imports run one way (core <- engine <- study <- report <- cli),
no module imports itself back through others, and the core imports nothing above it.

The graph is read from the source (every ``import`` statement, at module level or inside a
function: a lazy import is still a dependency), so a new module is checked without being
listed here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "c0tool"
#: the layers from the bottom up; a module may import its own layer and those below it
LAYERS = ("core", "engine", "study", "report", "cli")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py")) if "__pycache__" not in p.parts}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The c0tool modules that ``name`` imports (``from . import x`` of a module counts as x)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "c0tool"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "c0tool":
                continue
            subs = {f"{target}.{a.name}" for a in node.names} & known
            out |= subs if subs else {target}
    return {m for m in out if m != name}


def _layer(name: str) -> int | None:
    parts = name.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    mods = _modules()
    return {name: _imports(name, path, set(mods)) for name, path in mods.items()}


def test_every_module_lives_in_a_layer(graph):
    loose = sorted(m for m in graph if _layer(m) is None and m not in ("c0tool", "c0tool.__main__"))
    assert loose == [], f"modules outside the layer folders {LAYERS}: {loose}"


def test_no_import_runs_up_a_layer(graph):
    upward = sorted(f"{a} -> {b}" for a, deps in graph.items() for b in deps
                    if _layer(a) is not None and _layer(b) is not None and _layer(b) > _layer(a))
    assert upward == []


def test_the_core_imports_nothing_outside_the_core(graph):
    # the package root only for __version__: c0tool/__init__ itself imports nothing at load
    outside = sorted(f"{a} -> {b}" for a, deps in graph.items() if _layer(a) == 0 for b in deps
                     if _layer(b) != 0 and b != "c0tool")
    assert outside == []
    root = ast.parse((PACKAGE / "__init__.py").read_text())
    assert not [n for n in root.body if isinstance(n, (ast.Import, ast.ImportFrom))]


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components: any component of two or more is a circle."""
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def test_there_is_no_import_circle(graph):
    assert _circles(graph) == []


def test_each_layer_says_what_it_is_and_what_it_may_import():
    for layer in LAYERS:
        doc = ast.get_docstring(ast.parse((PACKAGE / layer / "__init__.py").read_text())) or ""
        assert "May import" in doc, layer


def test_the_checker_sees_a_circle_and_an_upward_import(tmp_path):
    """The walk itself: on a made-up graph the checks fail as they should."""
    fake = {"c0tool.core.a": {"c0tool.report.x"}, "c0tool.report.x": {"c0tool.core.a"}, "c0tool.cli.y": set()}
    assert any(_layer(b) > _layer(a) for a, deps in fake.items() for b in deps)
    assert _circles(fake) == [["c0tool.core.a", "c0tool.report.x"]]
    (tmp_path / "m.py").write_text("from ..engine import tune\nfrom . import other\n")
    got = _imports("c0tool.core.m", tmp_path / "m.py", {"c0tool.core.other"})
    assert got == {"c0tool.engine", "c0tool.core.other"}
