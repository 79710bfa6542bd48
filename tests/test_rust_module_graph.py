"""The Rust core's modules use each other without cycles.

The module tree is read from the `mod` declarations, starting at `lib.rs` (a
``#[path = ...] mod x;`` makes that file a child of the declaring module, like any `mod x;`).
Every `use` and every `super::`/`crate::`/`self::` path in code (not in comments or strings)
is a reference from the module it is written in to the module it names. A reference between
two modules counts as an edge between the two children of their common ancestor that hold
them; a module using its parent or its own child is no edge. Among the children of each
module, the edges must not form a cycle.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ROOT / "crates" / "etsmc-core" / "src"

Module = tuple[str, ...]  # the path below `crate`, e.g. ("sim", "harness", "central")

_TOKEN = re.compile(
    r"""
    (?P<skip>//[^\n]*|/\*.*?\*/|\s+)
  | (?P<string>b?r(?P<hashes>\#*)".*?"(?P=hashes)|b?"(?:\\.|[^"\\])*")
  | (?P<char>b?'(?:\\.|[^'\\])')
  | (?P<lifetime>'\w+)
  | (?P<ident>[A-Za-z_]\w*)
  | (?P<path>::)
  | (?P<number>\d[\w.]*)
  | (?P<punct>.)
    """,
    re.X | re.S,
)


@dataclass(frozen=True)
class Token:
    kind: str
    text: str
    line: int


def tokens(source: str) -> list[Token]:
    """Rust tokens of `source` without comments and whitespace (strings keep their text)."""
    out: list[Token] = []
    line = 1
    for m in _TOKEN.finditer(source):
        kind = m.lastgroup  # the outer group of a raw string, "string"
        assert kind is not None, f"untokenizable text at line {line}"
        if kind != "skip":
            out.append(Token(kind, m.group(), line))
        line += m.group().count("\n")
    return out


def _use_tree(toks: list[Token], i: int, prefix: list[str], out: list[list[str]]) -> int:
    """Expands the use tree at `toks[i]` into paths appended to `out`; returns the index after it."""
    path = list(prefix)
    while True:
        t = toks[i]
        if t.text == "{":
            i += 1
            while toks[i].text != "}":
                i = _use_tree(toks, i, path, out)
                if toks[i].text == ",":
                    i += 1
            i += 1
            return i
        if t.text == "*":
            out.append(path)
            return i + 1
        if t.kind != "ident":
            raise AssertionError(f"unexpected {t.text!r} in a use at line {t.line}")
        if t.text != "self" or not path:
            path.append(t.text)
        i += 1
        if toks[i].text == "::":
            i += 1
            continue
        if toks[i].text == "as":
            i += 2
        out.append(path)
        return i


@dataclass
class Crate:
    """The module tree of a crate and the references between its modules."""

    files: dict[Module, Path] = field(default_factory=dict)
    modules: set[Module] = field(default_factory=set)
    #: (from module, named path, file, line), the path already made absolute.
    references: list[tuple[Module, Module, str, int]] = field(default_factory=list)

    def read(self, file: Path, module: Module, root: Path) -> None:
        self.files[module] = file
        self.modules.add(module)
        toks = tokens(file.read_text())
        own_dir = file.parent if file.name in ("lib.rs", "mod.rs") else file.parent / file.stem
        scopes: list[tuple[Module, int]] = [(module, 0)]  # inline modules open, with their depth
        depth = 0
        pending_path: str | None = None
        rel = file.relative_to(root).as_posix()
        i = 0
        while i < len(toks):
            t = toks[i]
            scope = scopes[-1][0]
            if t.text == "#" and [x.text for x in toks[i + 1 : i + 4]] == ["[", "path", "="]:
                pending_path = toks[i + 4].text.strip('"')
                i += 6
                continue
            if t.text == "mod" and toks[i + 1].kind == "ident":
                name, after = toks[i + 1].text, toks[i + 2].text
                child = (*scope, name)
                if after == "{":
                    self.modules.add(child)
                    depth += 1
                    scopes.append((child, depth))
                    i += 3
                    continue
                if after == ";":
                    assert scope == module, f"{rel}:{t.line}: `mod {name};` inside an inline module"
                    if pending_path is not None:
                        target = file.parent / pending_path
                    elif (own_dir / f"{name}.rs").exists():
                        target = own_dir / f"{name}.rs"
                    else:
                        target = own_dir / name / "mod.rs"
                    assert target.exists(), f"{rel}:{t.line}: no file for `mod {name};`"
                    self.read(target, child, root)
                    pending_path = None
                    i += 3
                    continue
            if t.text == "use":
                paths: list[list[str]] = []
                i = _use_tree(toks, i + 1, [], paths)
                for p in paths:
                    self._refer(scope, p, rel, t.line)
                continue
            if t.text in ("super", "crate", "self") and i + 1 < len(toks) and toks[i + 1].text == "::":
                p = [t.text]
                i += 1
                while i + 1 < len(toks) and toks[i].text == "::" and toks[i + 1].kind == "ident":
                    p.append(toks[i + 1].text)
                    i += 2
                self._refer(scope, p, rel, t.line)
                continue
            if t.text == "{":
                depth += 1
            elif t.text == "}":
                if scopes[-1][1] == depth:
                    scopes.pop()
                depth -= 1
            i += 1

    def _refer(self, scope: Module, path: list[str], rel: str, line: int) -> None:
        base = list(scope)
        rest = list(path)
        if rest[0] == "crate":
            base, rest = [], rest[1:]
        elif rest[0] in ("super", "self"):
            while rest and rest[0] in ("super", "self"):
                if rest.pop(0) == "super":
                    base.pop()
        elif (*scope, rest[0]) not in self.modules and rest[0] not in ("super", "self"):
            return  # an outside crate (core, std, ...) or an item of this module
        self.references.append((scope, (*base, *rest), rel, line))

    def module_of(self, path: Module) -> Module:
        """The longest prefix of `path` that is a module (the rest names items)."""
        for n in range(len(path), -1, -1):
            if path[:n] in self.modules:
                return path[:n]
        raise AssertionError(path)

    def sibling_edges(self) -> dict[tuple[Module, Module], tuple[str, int]]:
        """Edges between sibling modules, each with one file and line that makes it."""
        edges: dict[tuple[Module, Module], tuple[str, int]] = {}
        for source, named, rel, line in self.references:
            target = self.module_of(named)
            n = 0
            while n < min(len(source), len(target)) and source[n] == target[n]:
                n += 1
            if n == len(source) or n == len(target):
                continue  # one holds the other
            edges.setdefault((source[: n + 1], target[: n + 1]), (rel, line))
        return edges


def read_crate(src: Path) -> Crate:
    crate = Crate()
    crate.read(src / "lib.rs", (), src)
    return crate


def cycles(crate: Crate) -> list[str]:
    """Every cycle found by a depth-first search over the sibling edges, as text."""
    edges = crate.sibling_edges()
    graph: dict[Module, list[Module]] = {}
    for a, b in sorted(edges):
        graph.setdefault(a, []).append(b)
    state: dict[Module, int] = {}  # 1: on the path, 2: done
    found: list[str] = []

    def name(m: Module) -> str:
        return "::".join(("crate", *m))

    def visit(m: Module, path: list[Module]) -> None:
        state[m] = 1
        for dep in graph.get(m, []):
            if state.get(dep) == 1:
                loop = [*path[path.index(dep) :], dep] if dep in path else [m, dep]
                hops = [f"{name(a)} -> {name(b)} ({':'.join(map(str, edges[a, b]))})" for a, b in zip(loop, loop[1:])]
                found.append("cycle: " + "; ".join(hops))
            elif dep not in state:
                visit(dep, [*path, dep])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    return found


def test_the_module_tree_is_read() -> None:
    crate = read_crate(CORE)
    assert {("sim", "harness", "central"), ("sim", "located", "grid"), ("expr", "math"), ("sim", "preset", "constants")} <= crate.modules
    assert crate.files[("sim", "harness", "central")] == CORE / "sim" / "central.rs"
    edges = crate.sibling_edges()
    assert (("sim", "harness"), ("sim", "kernels")) in edges  # `use super::kernels::{..}`
    assert (("local",), ("reaching",)) in edges  # `use crate::reaching::ReachingLaw`
    assert not any(a == ("sim",) or b == ("sim",) for a, b in edges if len(a) > 1)


def test_a_cycle_is_found_and_a_path_child_is_none(tmp_path: Path) -> None:
    (tmp_path / "lib.rs").write_text("mod a;\nmod b;\nmod p;\n")
    (tmp_path / "a.rs").write_text('use crate::b::{X, Y as Z};\nconst S: &str = "super::p::q";\n')
    (tmp_path / "b.rs").write_text("// use super::p::Q;\nfn f() -> u8 {\n    super::a::g()\n}\n")
    (tmp_path / "p.rs").write_text('#[path = "pq.rs"]\nmod q;\nuse q::Z;\npub use self::q::W;\n')
    (tmp_path / "pq.rs").write_text("use super::{Y, super::a};\nmod tests {\n    use super::super::*;\n}\n")
    crate = read_crate(tmp_path)
    assert ("p", "q") in crate.modules and ("p", "q", "tests") in crate.modules
    assert set(crate.sibling_edges()) == {(("a",), ("b",)), (("b",), ("a",)), (("p",), ("a",))}
    assert cycles(crate) == ["cycle: crate::a -> crate::b (a.rs:1); crate::b -> crate::a (b.rs:3)"]


def test_no_module_cycles_in_the_core() -> None:
    found = cycles(read_crate(CORE))
    assert not found, "\n".join(found)
