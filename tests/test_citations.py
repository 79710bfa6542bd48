"""Docstrings cite what users have: README sections (that exist) and docs/, not a SPEC file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted([*(ROOT / "python" / "etsmc").glob("*.py"), *(ROOT / "crates").glob("etsmc-*/src/**/*.rs")])

#: Files allowed to cite SPEC, with how many times: none (the test fails when a file
#: cites it).
STILL_CITING: dict[str, int] = {}


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def test_sources_are_found() -> None:
    names = {_rel(p) for p in SOURCES}
    assert {"python/etsmc/graph.py", "crates/etsmc-core/src/lib.rs"} <= names


@pytest.mark.parametrize("path", SOURCES, ids=_rel)
def test_no_spec_citations(path: Path) -> None:
    count = len(re.findall(r"\bSPEC\b", path.read_text()))
    assert count <= STILL_CITING.get(_rel(path), 0), f"{_rel(path)} cites SPEC {count} times"


def test_cited_readme_sections_exist() -> None:
    headings = [h.strip() for h in re.findall(r"^## (.+)$", (ROOT / "README.md").read_text(), re.M)]
    cited: set[str] = set()
    for path in SOURCES:
        text = re.sub(r"\s*\n\s*(?://[!/]?|#)?\s*", " ", path.read_text())  # join wrapped comment lines
        cited |= set(re.findall(r'README, "([^"]+)"', text))
        cited |= {m for m in re.findall(r"README, ([A-Z][A-Za-z ]+?)(?=[:;,.)]|$| [a-z(])", text)}
    assert cited, "no README citations found"
    for section in cited:
        assert any(h == section or h.startswith(section + " ") for h in headings), (section, headings)
