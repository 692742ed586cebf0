"""The package's structure: the physics core's modules import each other one way only."""

from __future__ import annotations

import ast
from pathlib import Path

import birdflight.core

CORE = Path(birdflight.core.__file__).parent


def _type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def core_imports(source: str) -> set[str]:
    """The core modules a core module's source imports, at any depth (a function's lazy import
    counts: it is a dependency all the same); imports under ``if TYPE_CHECKING`` do not run and
    are left out."""
    out: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.ImportFrom):
            if node.level == 1 and node.module is None:  # from . import kernel
                out.update(a.name for a in node.names)
            elif node.level == 1 and node.module is not None:  # from .kernel import x
                out.add(node.module.split(".")[0])
            elif node.level == 0 and node.module and node.module.startswith("birdflight.core."):
                out.add(node.module.split(".")[2])
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("birdflight.core."):
                    out.add(a.name.split(".")[2])
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(source))
    return out


def import_graph() -> dict[str, set[str]]:
    mods = {p.stem: p for p in CORE.glob("*.py") if p.stem != "__init__"}
    return {m: core_imports(p.read_text()) & set(mods) - {m} for m, p in mods.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import cycle, each once, as the modules along it (depth-first search)."""
    found: list[list[str]] = []
    seen: set[frozenset[str]] = set()

    def walk(path: list[str]) -> None:
        for nxt in sorted(graph[path[-1]]):
            if nxt == path[0]:
                if frozenset(path) not in seen:
                    seen.add(frozenset(path))
                    found.append([*path, nxt])
            elif nxt not in path and nxt > path[0]:  # each cycle from its least module
                walk([*path, nxt])

    for start in sorted(graph):
        walk([start])
    return found


def test_import_parser_sees_every_kind_of_import():
    src = (
        "from . import kernel as K\n"
        "from .params import Scenario\n"
        "from typing import TYPE_CHECKING\n"
        "import birdflight.core.aero\n"
        "if TYPE_CHECKING:\n"
        "    from .geometry import Bird\n"
        "def f():\n"
        "    from .landing import perch_row\n"
    )
    assert core_imports(src) == {"kernel", "params", "aero", "landing"}


def test_cycle_finder_finds_a_cycle_and_only_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_core_has_no_import_cycle():
    """The core's modules form a layered graph: no module imports one that imports it back,
    directly or through others, even inside a function (a lazy import that dodges a cycle at
    load time still ties the two modules together)."""
    graph = import_graph()
    assert {"kernel", "flight", "targeting", "params"} <= set(graph)  # the parser saw the core
    found = cycles(graph)
    assert found == [], "import cycles in birdflight.core: " + "; ".join(
        " -> ".join(c) for c in found
    )
