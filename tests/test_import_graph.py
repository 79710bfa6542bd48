"""The package's modules import each other without cycles, counting imports inside
functions (which hide a cycle from the interpreter but not from a reader)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "python" / "etsmc"


def _imports(path: Path) -> set[str]:
    """The etsmc modules that ``path`` imports anywhere (``etsmc.x`` or ``from etsmc import x``)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("etsmc"):
            if node.module == "etsmc":
                out.update(f"etsmc.{a.name}" for a in node.names)
            else:
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("etsmc."))
    return out


def test_no_import_cycles() -> None:
    modules = {f"etsmc.{p.stem}": p for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    graph = {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}
    assert graph["etsmc.table"] and "etsmc.scenario" not in graph["etsmc.table"]
    state: dict[str, int] = {}  # 1: on the path, 2: done

    def visit(name: str, path: list[str]) -> None:
        state[name] = 1
        for dep in sorted(graph[name]):
            if state.get(dep) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path, name, dep]))
            if dep not in state:
                visit(dep, [*path, name])
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [])
