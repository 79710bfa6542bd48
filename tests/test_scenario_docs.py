"""docs/scenario.md against the reader: every key and function it knows is documented,
and every example on the page runs.

The key lists, the rules and the functions come from the compiled module (the reader's
own tables, crates/etsmc-core/src/sim/schema.rs and expr/func.rs), so a key added there
and not documented fails here. A ```toml block is a complete scenario, loaded with
``Scenario.from_toml`` and simulated; one whose first line is ``# fragment`` is a few
tables, run with them put in place of those of the first complete block. The ```python
blocks are doctests, run in order in one namespace.
"""

from __future__ import annotations

import doctest
import re
import tomllib
from pathlib import Path
from typing import Any

import pytest

import etsmc
from etsmc import _etsmc

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenario.md"
TEXT = DOC.read_text(encoding="utf-8")
FRAGMENT = "# fragment"

KEY_LISTS = [
    "SECTIONS",
    "SIMULATION_KEYS",
    "GRAPH_KEYS",
    "LEADER_KEYS",
    "FOLLOWER_KEYS",
    "TABLE_KEYS",
    "KIND_KEYS",
    "CONTROLLER_KEYS",
    "TRIGGER_OPTIONS",
    "EDGE_COLUMNS",
]


def blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```$", TEXT, flags=re.S | re.M)


def _code_spans() -> str:
    """The text of the page's inline code spans (fenced blocks left out), one per line."""
    prose = re.sub(r"^```.*?^```$", "", TEXT, flags=re.S | re.M)
    return "\n".join(" ".join(span.split()) for span in prose.split("`")[1::2])


CODE = _code_spans()


def documented(name: str) -> bool:
    """``name`` appears as a word of an inline code span (`name`, `x[j]`, `sin cos`)."""
    return re.search(rf"(?<![\w.]){re.escape(name)}(?![\w])", CODE) is not None


@pytest.mark.parametrize("lst", KEY_LISTS)
def test_every_key_of_the_reader_is_documented(lst: str) -> None:
    keys = getattr(_etsmc, lst)
    assert keys, lst
    missing = [k for k in keys if not documented(k)]
    assert not missing, f"{lst}: not in docs/scenario.md: {missing}"


def test_every_section_has_its_heading() -> None:
    for section in _etsmc.SECTIONS:
        heading = f"### `[[{section}]]`" if section == "followers" else f"### `[{section}]`"
        assert heading in TEXT, heading


@pytest.mark.parametrize("rule", _etsmc.RULES)
def test_every_rule_and_its_parameters_are_documented(rule: str) -> None:
    rows = [line for line in TEXT.splitlines() if line.startswith(f"| `{rule}` |")]
    assert len(rows) == 1, f"one row of the rule table for {rule}"
    for name, default in _etsmc.rule_parameters(rule):
        assert f"`{name}`" in rows[0], (rule, name)
        if default is not None:
            assert f"`{name}` (`{default:g}`)" in rows[0], (rule, name, default)


def test_the_rules_that_refuse_level_mode_are_the_documented_ones() -> None:
    base = etsmc.presets.sinha2017(dt=1e-3, t_end=0.01)
    refused = []
    for rule in _etsmc.RULES:
        params = {n: (d if d is not None else 0.5) for n, d in _etsmc.rule_parameters(rule)}
        try:
            base.with_overrides(trigger={"rule": rule, **params, "mode": "level"})
        except etsmc.ConfigError as err:
            assert err.field == "trigger.mode", err
            refused.append(rule)
    assert refused == ["relative", "decaying", "dynamic"]
    assert "`relative`, `decaying` and `dynamic` are defined on the gap" in TEXT


def test_every_function_is_documented() -> None:
    names = [name for name, _ in _etsmc.FUNCTIONS]
    assert etsmc.expressions.FUNCTIONS == dict(_etsmc.FUNCTIONS)
    missing = [n for n in names if not documented(n)]
    assert not missing, missing
    one = " ".join(n for n, a in _etsmc.FUNCTIONS if a == 1)
    two = " ".join(n for n, a in _etsmc.FUNCTIONS if a == 2)
    flat = " ".join(TEXT.split())
    assert f"Functions of one argument: `{one}`; of two: `{two}`." in flat


def _complete() -> str:
    full = [b for b in blocks("toml") if not b.startswith(FRAGMENT)]
    assert full, "docs/scenario.md has a complete scenario"
    return full[0]


@pytest.mark.parametrize("k", range(len(blocks("toml"))))
def test_toml_example_loads_and_runs(k: int, tmp_path: Path) -> None:
    block = blocks("toml")[k]
    if block.startswith(FRAGMENT):
        data: dict[str, Any] = tomllib.loads(_complete())
        data.update(tomllib.loads(block))
        scenario = etsmc.Scenario.from_dict(data)
    else:
        path = tmp_path / "scenario.toml"
        path.write_text(block, encoding="utf-8")
        scenario = etsmc.Scenario.from_toml(path)
    result = etsmc.simulate(scenario)
    assert result.summary().height == scenario.n


def test_python_examples_run() -> None:
    parser = doctest.DocTestParser()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    globs: dict[str, Any] = {}
    sources = blocks("python")
    assert sources
    for k, source in enumerate(sources):
        test = parser.get_doctest(source, globs, f"docs/scenario.md python block {k}", str(DOC), 0)
        runner.run(test, clear_globs=False)
        globs = test.globs
    assert runner.failures == 0


def test_a_trigger_table_with_a_rule_in_a_sweep_file_replaces_the_trigger(tmp_path: Path) -> None:
    base = etsmc.presets.sinha2017(dt=1e-3, t_end=0.1)
    grid = tmp_path / "grid.toml"
    grid.write_text('[grid]\ntrigger = [{ rule = "periodic", h = 1e-2 }, { rule = "static", c0 = 1e-3 }]\n')
    rules = [base.with_overrides(o).trigger.rule for o in etsmc.sweeps.load_grid(grid)]
    assert rules == ["periodic", "static"]
    runs = tmp_path / "runs.toml"
    runs.write_text('[[runs]]\ntrigger = { rule = "periodic", h = 1e-2 }\n')
    (o,) = etsmc.sweeps.load_grid(runs)
    assert o == {"trigger": {"rule": "periodic", "h": 1e-2}}  # a trigger with a rule: replaced
    assert base.with_overrides(o).trigger == etsmc.Trigger.periodic(1e-2)
    runs.write_text("[[runs]]\ntrigger = { c0 = 1e-2 }\n")  # no rule: keys set one by one
    assert etsmc.sweeps.load_grid(runs) == [{"trigger.c0": 1e-2}]
    assert 'trigger = [{ rule = "periodic", h = 1e-2 }, { rule = "static", c0 = 1e-3 }]' in TEXT


def test_an_own_trigger_without_rule_follows_a_trigger_override() -> None:
    d = etsmc.presets.sinha2017(dt=1e-3, t_end=0.1).to_dict()
    d["followers"][0]["trigger"] = {"c0": 1e-3}
    d["followers"][1]["trigger"] = {"rule": "periodic", "h": 1e-2}
    changed = etsmc.Scenario.from_dict(d).with_overrides({"trigger.c1": 0.5})
    # What runs (the spec read by the core) is what the typed followers show.
    runs = etsmc._etsmc.Spec.read(*changed._source)[1]["followers"]
    assert runs[0]["trigger"]["params"] == {"g1": 0.8, "g2": 0.8, "c0": 1e-3, "c1": 0.5, "beta": 1.0}
    assert runs[1]["trigger"]["params"] == {"h": 1e-2}
    assert changed.followers[0].trigger.params == runs[0]["trigger"]["params"]


@pytest.mark.parametrize("module", ["etsmc.errors", "etsmc.expressions"])
def test_docstring_examples(module: str) -> None:
    import importlib

    failed, attempted = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert attempted > 0
    assert failed == 0


def test_readme_example_runs(tmp_path: Path) -> None:
    readme = (DOC.parent.parent / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Scenario format", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"^```toml\n(.*?)^```$", section, flags=re.S | re.M)
    path = tmp_path / "readme.toml"
    path.write_text(block, encoding="utf-8")
    scenario = etsmc.Scenario.from_toml(path)
    assert etsmc.simulate(scenario).summary().height == scenario.n
    assert "docs/scenario.md" in section


#: The class and the key behind each keyword default of the typed classes.
_CLASS_DEFAULTS = [
    (etsmc.Scenario, "record_every", "simulation.record_every"),
    (etsmc.Scenario, "record", "simulation.record"),
    (etsmc.Scenario, "settle_tol", "simulation.settle_tol"),
    (etsmc.Scenario, "events", "simulation.events"),
    (etsmc.Trigger, "signal", "trigger.signal"),
    (etsmc.Trigger, "min_interval", "trigger.min_interval"),
    (etsmc.Trigger, "max_interval", "trigger.max_interval"),
    (etsmc.Leader, "disturbance", "agent.disturbance"),
    (etsmc.Follower, "disturbance", "agent.disturbance"),
    (etsmc.FollowerKind, "disturbance", "agent.disturbance"),
    (etsmc.Follower, "offset", "followers.offset"),
]


def test_the_classes_defaults_are_the_readers_and_documented() -> None:
    """Every keyword default of a scenario key in the Python classes is the reader's
    (``_etsmc.DEFAULTS``, from crates/etsmc-core/src/sim/schema.rs), and docs/scenario.md
    gives it in the row of its key; no other field of those classes has a default that
    is not None or empty (those are the reader's to fill)."""
    import dataclasses

    assert sorted({key for _, _, key in _CLASS_DEFAULTS}) == sorted(_etsmc.DEFAULTS)
    for cls, name, key in _CLASS_DEFAULTS:
        assert cls.__dataclass_fields__[name].default == _etsmc.DEFAULTS[key], (cls, name)
    listed = {(cls, name) for cls, name, _ in _CLASS_DEFAULTS}
    for cls in {cls for cls, _, _ in _CLASS_DEFAULTS}:
        for f in dataclasses.fields(cls):
            if (cls, f.name) not in listed and f.default is not dataclasses.MISSING:
                assert f.default is None, (cls.__name__, f.name, f.default)
    rows: dict[str, list[str]] = {}
    for line in TEXT.splitlines():
        if line.startswith("| `"):
            rows.setdefault(line.split("|")[1].strip().strip("`"), []).append(line)
    for key, value in _etsmc.DEFAULTS.items():
        shown = []  # the default column of every row of this key, as TOML values
        for line in rows[key.split(".")[1]]:
            cell = re.findall(r"`([^`]*)`", line.split("|")[3])
            if cell:
                shown.append(tomllib.loads(f"v = {cell[0]}")["v"])
        assert value in shown, (key, value, shown)
