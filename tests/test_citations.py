"""Docstrings and comments cite what users have: README sections (that exist) and
docs/scenario.md sections (that exist), not a SPEC file: in the package and the crates'
sources, and in the examples, the tests and the benchmarks that users read and run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TEXT = (".py", ".rs", ".c", ".h", ".md")
SOURCES = sorted([*(ROOT / "python" / "etsmc").glob("*.py"), *(ROOT / "crates").glob("etsmc-*/src/**/*.rs")])
#: What users are pointed to besides the sources: the examples the README tells them to
#: run, the tests and the benchmarks, and the docs themselves. This file is left out: it
#: names the word it looks for.
OTHERS = sorted(
    p
    for p in [
        ROOT / "README.md",
        *(ROOT / "docs").rglob("*"),
        *(ROOT / "examples").rglob("*"),
        *(ROOT / "crates").glob("etsmc-*/examples/**/*"),
        *(ROOT / "crates").glob("etsmc-*/tests/**/*"),
        *(ROOT / "tests").rglob("*"),
        *(ROOT / "benchmarks").rglob("*"),
    ]
    if p.suffix in TEXT and p.is_file() and p != Path(__file__).resolve()
)
FILES = [*SOURCES, *OTHERS]

#: Files allowed to cite SPEC, with how many times: none (the test fails when a file
#: cites it).
STILL_CITING: dict[str, int] = {}


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def test_sources_are_found() -> None:
    names = {_rel(p) for p in FILES}
    assert {
        "python/etsmc/graph.py",
        "crates/etsmc-core/src/lib.rs",
        "crates/etsmc-core/examples/paper_hardcoded.rs",
        "crates/etsmc-core/tests/common/mod.rs",
        "crates/etsmc-ffi/examples/firmware.rs",
        "examples/c/main.c",
        "tests/test_reference.py",
        "benchmarks/baselines.py",
        "docs/scenario.md",
    } <= names
    assert "tests/test_citations.py" not in names


@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_no_spec_citations(path: Path) -> None:
    count = len(re.findall(r"\bSPEC\b", path.read_text()))
    assert count <= STILL_CITING.get(_rel(path), 0), f"{_rel(path)} cites SPEC {count} times"


def _joined(path: Path) -> str:
    """The text of `path` with wrapped comment lines joined."""
    return re.sub(r"\s*\n\s*(?://[!/]?|#)?\s*", " ", path.read_text())


def test_cited_readme_sections_exist() -> None:
    headings = [h.strip() for h in re.findall(r"^## (.+)$", (ROOT / "README.md").read_text(), re.M)]
    cited: set[str] = set()
    for path in FILES:
        text = _joined(path)
        cited |= set(re.findall(r'README, "([^"]+)"', text))
        cited |= {m for m in re.findall(r"README, ([A-Z][A-Za-z ]+?)(?=[:;,.)]|$| [a-z(])", text)}
    assert cited, "no README citations found"
    for section in cited:
        assert any(h == section or h.startswith(section + " ") for h in headings), (section, headings)


def test_cited_scenario_sections_exist() -> None:
    """``docs/scenario.md, `[trigger]``` or ``docs/scenario.md, "Errors"`` names a heading."""
    doc = ROOT / "docs" / "scenario.md"
    headings = {h.strip().strip("`") for h in re.findall(r"^#{2,4} (.+)$", doc.read_text(), re.M)}
    cited: dict[str, str] = {}
    for path in FILES:
        for section in re.findall(r'docs/scenario\.md, (?:``?([^`]+)``?|"([^"]+)")', _joined(path)):
            cited.setdefault(section[0] or section[1], _rel(path))
    assert {"[controller]", "[trigger]", "Errors"} <= set(cited)
    for section, where in cited.items():
        assert section in headings, (section, where, sorted(headings))
