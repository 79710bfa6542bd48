"""Malformed scenarios: each one is refused before any work, with the specific exception
and the offending field in the message (docs/scenario.md, "Errors"; issue 5, item 3).

Every case mutates the paper's example (:func:`etsmc.presets.sinha2017`) as a dict and
is run twice: as that dict (:meth:`Scenario.from_dict`) and as the TOML text written
from it (:meth:`Scenario.from_toml`). A second table edits the TOML text itself. The
base scenario has 10^6 steps (about 1.5 s of work even summary-only), so a check that
happened only after the run had started would break the one-second bound asserted here.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import etsmc
from etsmc import ConfigError, EtsmcError, ExpressionError, GraphError, Scenario, _toml, presets

INF = math.inf
NAN = math.nan
BOUND = 1.0  # seconds: "before any work", not a speed benchmark

BASE = presets.sinha2017(dt=1e-4, t_end=100.0).with_overrides(record="summary").to_dict()
DELETE = object()


def base() -> dict[str, Any]:
    return copy.deepcopy(BASE)


@dataclasses.dataclass(frozen=True)
class Case:
    """``path`` (keys and 0-based list indices into the scenario dict) set to ``value``
    (or deleted), or ``edit`` applied to the whole dict; ``error`` and ``field`` are
    what must come back (``column`` too, for expressions)."""

    id: str
    error: type[Exception]
    field: str | None
    path: tuple[Any, ...] = ()
    value: Any = None
    edit: Callable[[dict[str, Any]], None] | None = None
    column: int | None = None
    toml: bool = True  # also as TOML text (False: the value has no TOML form)

    def apply(self) -> dict[str, Any]:
        data = base()
        if self.edit is not None:
            self.edit(data)
            return data
        node = data
        for key in self.path[:-1]:
            node = node[key]
        if self.value is DELETE:
            del node[self.path[-1]]
        else:
            node[self.path[-1]] = self.value
        return data


def c(id: str, path: tuple[Any, ...], value: Any, error: type[Exception], field: str | None, **kw: Any) -> Case:
    return Case(id=id, path=path, value=value, error=error, field=field, **kw)


def e(id: str, edit: Callable[[dict[str, Any]], None], error: type[Exception], field: str | None, **kw: Any) -> Case:
    return Case(id=id, edit=edit, error=error, field=field, **kw)


def _all_followers(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def edit(d: dict[str, Any]) -> None:
        for f in d["followers"]:
            f[key] = value

    return edit


def _trigger(table: dict[str, Any]) -> Callable[[dict[str, Any]], None]:
    def edit(d: dict[str, Any]) -> None:
        d["trigger"] = table

    return edit


def _two_dimensional(d: dict[str, Any]) -> None:
    """m = 2 everywhere, except follower 3's dynamics (one expression too few)."""
    d["leader"].update(dynamics=["cos(t)", "sin(t)"], x0=[0.0, 0.0])
    for f in d["followers"]:
        f.update(dynamics=["0", "0"], x0=[1.0, 2.0], offset=[0.0, 0.0])
    d["followers"][2]["dynamics"] = ["0"]


def _followers_only(count: int) -> Callable[[dict[str, Any]], None]:
    def edit(d: dict[str, Any]) -> None:
        d["followers"] = d["followers"][:count]
        d["graph"] = {"pinning": [1.0] * count}

    return edit


SIM = "simulation"
CTRL = "controller"
TRIG = "trigger"
ADJ = ("graph", "adjacency")
PERIODIC = {"rule": "periodic", "h": 1e-3, "signal": "tracking"}

CASES: list[Case] = [
    # -- [simulation] ---------------------------------------------------------------
    c("dt-zero", (SIM, "dt"), 0.0, ConfigError, "simulation.dt"),
    c("dt-negative", (SIM, "dt"), -1e-4, ConfigError, "simulation.dt"),
    c("dt-nan", (SIM, "dt"), NAN, ConfigError, "simulation.dt"),
    c("dt-inf", (SIM, "dt"), INF, ConfigError, "simulation.dt"),
    c("dt-above-t_end", (SIM, "dt"), 200.0, ConfigError, "simulation.dt"),
    c("dt-string", (SIM, "dt"), "1e-4", ConfigError, "simulation.dt"),
    c("dt-too-many-steps", (SIM, "dt"), 1e-12, ConfigError, "simulation.dt"),
    c("t_end-zero", (SIM, "t_end"), 0.0, ConfigError, "simulation.t_end"),
    c("t_end-negative", (SIM, "t_end"), -10.0, ConfigError, "simulation.t_end"),
    c("t_end-nan", (SIM, "t_end"), NAN, ConfigError, "simulation.t_end"),
    c("t_end-inf", (SIM, "t_end"), INF, ConfigError, "simulation.t_end"),
    c("t_end-bool", (SIM, "t_end"), True, ConfigError, "simulation.t_end"),
    c("t_end-missing", (SIM, "t_end"), DELETE, ConfigError, "simulation.t_end"),
    c("record_every-zero", (SIM, "record_every"), 0, ConfigError, "simulation.record_every"),
    c("record_every-negative", (SIM, "record_every"), -1, ConfigError, "simulation.record_every"),
    c("record_every-float", (SIM, "record_every"), 1.5, ConfigError, "simulation.record_every"),
    c("record-unknown", (SIM, "record"), "everything", ConfigError, "simulation.record"),
    c("settle_tol-zero", (SIM, "settle_tol"), 0.0, ConfigError, "simulation.settle_tol"),
    c("settle_tol-nan", (SIM, "settle_tol"), NAN, ConfigError, "simulation.settle_tol"),
    c("record_every-huge", (SIM, "record_every"), 2**70, ConfigError, "simulation.record_every", toml=False),
    c("dt-list", (SIM, "dt"), [1e-4], ConfigError, "simulation.dt"),
    c("simulation-unknown-key", (SIM, "dtt"), 1e-3, ConfigError, "simulation.dtt"),
    c("simulation-not-a-table", (SIM,), [1.0, 2.0], ConfigError, "simulation"),
    c("top-unknown-section", ("simulations",), {"dt": 1e-3}, ConfigError, "simulations"),
    c("top-missing-section", ("controller",), DELETE, ConfigError, "controller"),
    # -- [graph] --------------------------------------------------------------------
    c("adjacency-not-square", ADJ + (1,), [0.0, 0.0, 0.0], ConfigError, "graph.adjacency"),
    c("adjacency-too-few-rows", ADJ, [[0.0] * 4] * 3, ConfigError, "graph.adjacency"),
    c("adjacency-vs-pinning", ("graph", "pinning"), [1.0, 1.0, 0.0], ConfigError, "graph.pinning"),
    c("adjacency-negative", ADJ + (2, 1), -1.0, ConfigError, "graph.adjacency[2][1]"),
    c("adjacency-nan", ADJ + (2, 1), NAN, ConfigError, "graph.adjacency[2][1]"),
    c("adjacency-inf", ADJ + (2, 1), INF, ConfigError, "graph.adjacency[2][1]"),
    c("adjacency-string", ADJ + (2, 1), "1", ConfigError, "graph.adjacency[2][1]"),
    c("adjacency-self-loop", ADJ + (1, 1), 1.0, ConfigError, "graph.adjacency"),
    c("adjacency-3d-array", ADJ, np.zeros((4, 4, 2)), ConfigError, "graph.adjacency[0][0]", toml=False),
    e("followers-fewer-than-graph", lambda d: d["followers"].pop(), ConfigError, "graph.adjacency"),
    e("followers-more-than-graph", lambda d: d["followers"].append(dict(d["followers"][0])), ConfigError,
      "graph.adjacency"),  # fmt: skip
    c("pinning-negative", ("graph", "pinning", 0), -1.0, ConfigError, "graph.pinning[0]"),
    c("pinning-nan", ("graph", "pinning", 1), NAN, ConfigError, "graph.pinning[1]"),
    c("pinning-missing", ("graph", "pinning"), DELETE, ConfigError, "graph.pinning"),
    c("graph-adjacency-and-edges", ("graph", "edges"), [[3, 2, 1.0]], ConfigError, "graph"),
    c("graph-unreachable", ("graph", "pinning"), [1.0, 0.0, 0.0, 0.0], GraphError, "graph"),
    e("edges-out-of-range", lambda d: d.update(graph={"edges": [[1, 5, 1.0]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges[0]"),  # fmt: skip
    e("edges-zero-based", lambda d: d.update(graph={"edges": [[0, 1, 1.0]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges[0]"),  # fmt: skip
    e("edges-self-loop", lambda d: d.update(graph={"edges": [[2, 2, 1.0]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges"),  # fmt: skip
    e("edges-duplicate", lambda d: d.update(graph={"edges": [[2, 1, 1.0], [2, 1, 0.5]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges"),  # fmt: skip
    e("edges-negative", lambda d: d.update(graph={"edges": [[2, 1, -0.5]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges[0]"),  # fmt: skip
    e("edges-pair", lambda d: d.update(graph={"edges": [[2, 1]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges[0]"),  # fmt: skip
    e("edges-float-index", lambda d: d.update(graph={"edges": [[2.5, 1, 1.0]], "pinning": [1.0] * 4}),
      ConfigError, "graph.edges[0][0]"),  # fmt: skip
    # -- agents ---------------------------------------------------------------------
    e("no-followers", _followers_only(0), ConfigError, "followers"),
    c("followers-not-a-list", ("followers",), {"x0": 1.0}, ConfigError, "followers"),
    c("follower-unknown-key", ("followers", 1, "gain"), 2.0, ConfigError, "followers[2].gain"),
    c("follower-x0-nan", ("followers", 1, "x0"), NAN, ConfigError, "followers[2].x0"),
    c("follower-x0-inf", ("followers", 3, "x0"), -INF, ConfigError, "followers[4].x0"),
    c("follower-x0-m-mismatch", ("followers", 1), {"dynamics": ["0", "0"], "x0": [1.0, 2.0]},
      ConfigError, "followers[2].x0"),  # fmt: skip
    c("follower-offset-nan", ("followers", 0, "offset"), NAN, ConfigError, "followers[1].offset"),
    c("follower-offset-length", ("followers", 0, "offset"), [1.0, 2.0], ConfigError, "followers[1].offset"),
    c("follower-dynamics-missing", ("followers", 2, "dynamics"), DELETE, ConfigError, "followers[3].dynamics"),
    # The column of an unclosed parenthesis is the `(`.
    c("follower-dynamics-syntax", ("followers", 2, "dynamics"), "-x*cos(t) - sin(x", ExpressionError,
      "followers[3].dynamics", column=len("-x*cos(t) - sin(")),  # fmt: skip
    c("follower-dynamics-unknown-name", ("followers", 0, "dynamics"), "0.1*sinn(x)", ExpressionError,
      "followers[1].dynamics", column=5),  # fmt: skip
    c("follower-dynamics-x-index", ("followers", 0, "dynamics"), "x[1]", ExpressionError,
      "followers[1].dynamics"),  # fmt: skip
    c("follower-disturbance-bad", ("followers", 3, "disturbance"), "0.3*", ExpressionError,
      "followers[4].disturbance"),  # fmt: skip
    c("follower-disturbance-number", ("followers", 3, "disturbance"), 0.3, ConfigError,
      "followers[4].disturbance"),  # fmt: skip
    e("two-dimensional-dynamics-length", _two_dimensional, ConfigError, "followers[3].dynamics"),
    c("leader-x0-string", ("leader", "x0"), "0", ConfigError, "leader.x0"),
    c("leader-x0-nan", ("leader", "x0"), NAN, ConfigError, "leader.x0"),
    c("leader-offset", ("leader", "offset"), 1.0, ConfigError, "leader.offset"),
    c("leader-trigger", ("leader", "trigger"), {"h": 1e-3}, ConfigError, "leader.trigger"),
    c("leader-unknown-definition", ("leader", "dynamics"), "u1*cos(t)", ExpressionError, "leader.dynamics", column=1),
    c("leader-dynamics-bad", ("leader", "dynamics"), "u0*cos(t) + * 0.2", ExpressionError, "leader.dynamics",
      column=len("u0*cos(t) + *")),  # fmt: skip
    # -- [definitions] --------------------------------------------------------------
    c("definition-cycle", ("definitions",), {"u0": "w + 1", "w": "u0*2"}, ExpressionError, "definitions."),
    c("definition-reserved-name", ("definitions", "sin"), "1", ExpressionError, "definitions.sin"),
    c("definition-bad-name", ("definitions", "1a"), "1", ExpressionError, "definitions.1a"),
    c("definition-not-a-string", ("definitions", "u0"), 2.0, ConfigError, "definitions.u0"),
    c("definition-syntax", ("definitions", "u0"), "sin(", ExpressionError, "definitions.u0", column=5),
    # -- [controller] ---------------------------------------------------------------
    c("K-zero", (CTRL, "K"), 0.0, ConfigError, "controller.K"),
    c("K-negative", (CTRL, "K"), -15.0, ConfigError, "controller.K"),
    c("K-nan", (CTRL, "K"), NAN, ConfigError, "controller.K"),
    c("K-inf", (CTRL, "K"), INF, ConfigError, "controller.K"),
    c("tau-zero", (CTRL, "tau"), 0.0, ConfigError, "controller.tau"),
    c("tau-one", (CTRL, "tau"), 1.0, ConfigError, "controller.tau"),
    c("tau-nan", (CTRL, "tau"), NAN, ConfigError, "controller.tau"),
    c("law-unknown", (CTRL, "law"), "magic", ConfigError, "controller.law"),
    c("controller-unknown-key", (CTRL, "gain"), 1.0, ConfigError, "controller.gain"),
    # -- [trigger] ------------------------------------------------------------------
    c("rule-unknown", (TRIG, "rule"), "sometimes", ConfigError, "trigger.rule"),
    c("rule-foreign-parameter", (TRIG, "h"), 1e-3, ConfigError, "trigger.h"),
    c("rule-missing-parameter", (TRIG, "g1"), DELETE, ConfigError, "trigger.g1"),
    c("g1-negative", (TRIG, "g1"), -0.8, ConfigError, "trigger.g1"),
    c("g2-nan", (TRIG, "g2"), NAN, ConfigError, "trigger.g2"),
    c("beta-inf", (TRIG, "beta"), INF, ConfigError, "trigger.beta"),
    c("c0-negative", (TRIG, "c0"), -1e-4, ConfigError, "trigger.c0"),
    e("c0-c1-both-zero", lambda d: d["trigger"].update(c0=0.0, c1=0.0), ConfigError, "trigger."),
    c("signal-unknown", (TRIG, "signal"), "velocity", ConfigError, "trigger.signal"),
    c("mode-unknown", (TRIG, "mode"), "edge", ConfigError, "trigger.mode"),
    c("min_interval-negative", (TRIG, "min_interval"), -1.0, ConfigError, "trigger.min_interval"),
    c("min_interval-nan", (TRIG, "min_interval"), NAN, ConfigError, "trigger.min_interval"),
    c("max_interval-negative", (TRIG, "max_interval"), -1.0, ConfigError, "trigger.max_interval"),
    c("max_interval-nan", (TRIG, "max_interval"), NAN, ConfigError, "trigger.max_interval"),
    e("min_interval-above-max", lambda d: d[TRIG].update(min_interval=1e-2, max_interval=1e-3), ConfigError,
      "trigger.min_interval"),  # fmt: skip
    c("trigger-string", (TRIG,), "periodic", ConfigError, "trigger"),
    e("periodic-h-zero", _trigger({**PERIODIC, "h": 0.0}), ConfigError, "trigger.h"),
    e("periodic-h-nan", _trigger({**PERIODIC, "h": NAN}), ConfigError, "trigger.h"),
    e("periodic-foreign-c0", _trigger({**PERIODIC, "c0": 1.0}), ConfigError, "trigger.c0"),
    e("relative-level-mode", _trigger({"rule": "relative", "delta": 0.5, "c0": 0.0, "mode": "level"}),
      ConfigError, "trigger.mode"),  # fmt: skip
    e("dynamic-eta0-negative", _trigger({"rule": "dynamic", "delta": 0.5, "lambda": 1.0, "theta": 1.0, "eta0": -1.0}),
      ConfigError, "trigger.eta0"),  # fmt: skip
    c("follower-trigger-foreign", ("followers", 1, "trigger"), {"h": 1e-3}, ConfigError, "followers[2].trigger.h"),
    c("follower-trigger-bad-value", ("followers", 1, "trigger"), {"c0": -1.0}, ConfigError,
      "followers[2].trigger.c0"),  # fmt: skip
    c("follower-trigger-bool", ("followers", 1, "trigger"), {"c0": True}, ConfigError, "followers[2].trigger.c0"),
    # The scenario's trigger, which follower 3 (unpinned) takes: named where it is written.
    e("local-tracking-unpinned", lambda d: d[CTRL].update(law="local"), ConfigError, "trigger.signal"),
]


@dataclasses.dataclass(frozen=True)
class TextCase:
    """The base scenario's TOML text with ``old`` replaced by ``new`` (once)."""

    id: str
    old: str
    new: str
    error: type[Exception]
    field: str | None


TEXT_CASES: list[TextCase] = [
    TextCase("syntax-unclosed-table", "[simulation]", "[simulation", ConfigError, None),
    TextCase("syntax-missing-value", "dt = 0.0001", "dt = ", ConfigError, None),
    TextCase("duplicate-key", "dt = 0.0001", "dt = 0.0001\ndt = 0.001", ConfigError, None),
    TextCase("dt-as-string", "dt = 0.0001", 'dt = "1e-4"', ConfigError, "simulation.dt"),
    TextCase("leader-array-of-tables", "[leader]", "[[leader]]", ConfigError, "leader"),
    TextCase("K-typo", "K = 15.0", "k = 15.0", ConfigError, "controller.k"),
    TextCase("dt-negative", "dt = 0.0001", "dt = -0.0001", ConfigError, "simulation.dt"),
    TextCase("x0-nan", "x0 = 10.0", "x0 = nan", ConfigError, "followers[1].x0"),
    TextCase("adjacency-ragged", "[0.0, 1.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]", ConfigError, "graph.adjacency"),
]


def _check(err: BaseException, error: type[Exception], field: str | None, column: int | None = None) -> None:
    assert type(err) is error, f"{type(err).__name__}: {err}"
    assert isinstance(err, EtsmcError)
    if issubclass(error, ConfigError):
        assert isinstance(err, ValueError)
    if field is not None:
        assert field in str(err), str(err)
        got = getattr(err, "field", None)
        assert got is not None and got.startswith(field), (got, str(err))
    if isinstance(err, ConfigError):
        # Every ConfigError, raised in Rust or in Python, carries its field as a path too.
        got_field, got_path = getattr(err, "field", None), getattr(err, "path", None)
        assert (got_field is None) == (got_path is None), (got_field, got_path)
        if got_path is not None:
            assert _rendered(got_path) == got_field, (got_path, got_field)
    if column is not None:
        assert err.column == column, (err.column, str(err))  # type: ignore[attr-defined]


def _rendered(path: tuple[str | int, ...]) -> str:
    """A path as its field text: keys joined by dots, positions in brackets."""
    out = ""
    for seg in path:
        out += f"[{seg}]" if isinstance(seg, int) else (f".{seg}" if out else seg)
    return out


def _refused(load: Callable[[], Scenario]) -> BaseException:
    start = time.perf_counter()
    try:
        etsmc.simulate(load())
    except EtsmcError as err:
        took = time.perf_counter() - start
        assert took < BOUND, f"refused only after {took:.2f} s"
        return err
    raise AssertionError(f"accepted (ran for {time.perf_counter() - start:.2f} s)")


def test_the_tables_are_large_enough() -> None:
    assert len(CASES) >= 40
    assert len({case.id for case in CASES}) == len(CASES)
    assert len({case.id for case in TEXT_CASES}) == len(TEXT_CASES)


@pytest.mark.parametrize("case", CASES, ids=lambda case: case.id)
def test_malformed_dict(case: Case) -> None:
    data = case.apply()
    err = _refused(lambda: Scenario.from_dict(data))
    _check(err, case.error, case.field, case.column)


@pytest.mark.parametrize("case", [c for c in CASES if c.toml], ids=lambda case: case.id)
def test_malformed_toml(case: Case, tmp_path: Path) -> None:
    path = tmp_path / "scenario.toml"
    path.write_text(_toml.dumps(case.apply()))
    err = _refused(lambda: Scenario.from_toml(path))
    _check(err, case.error, case.field, case.column)


#: How many followers the long lists of :func:`test_a_long_list_gives_the_short_lists_error` have.
LONG = 300


def _long(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with followers 5..LONG added (copies of the paper's follower 4, each
    hearing the one before it), so that its followers are a long list."""
    adjacency = data["graph"]["adjacency"]
    edges = [[i + 1, j + 1, w] for i, row in enumerate(adjacency) for j, w in enumerate(row) if w]
    edges += [[k, k - 1, 1.0] for k in range(len(adjacency) + 1, LONG + 1)]
    data["graph"] = {"edges": edges, "pinning": [*data["graph"]["pinning"], *[0.0] * (LONG - len(adjacency))]}
    data["followers"] += [copy.deepcopy(BASE["followers"][3]) for _ in range(LONG - len(data["followers"]))]
    return data


@pytest.mark.parametrize(
    "case", [c for c in CASES if c.field and c.field.startswith("followers[")], ids=lambda case: case.id
)
def test_a_long_list_gives_the_short_lists_error(case: Case) -> None:
    """A long list of followers is read as the follower table it stands for (grouped into
    kinds), or as a list when the table cannot hold it; either way a follower's error is
    the short list's, word for word (the list is read again when the table is refused)."""
    short = _refused(lambda: Scenario.from_dict(case.apply()))
    data = _long(case.apply())
    assert len(data["followers"]) == LONG
    long = _refused(lambda: Scenario.from_dict(data))
    assert (type(long), long.field, long.path, str(long)) == (type(short), short.field, short.path, str(short))
    if case.column is not None:
        assert long.column == short.column  # type: ignore[attr-defined]


def test_the_long_base_scenario_is_valid_and_grouped() -> None:
    s = Scenario.from_dict(_long(base()))
    assert isinstance(s.followers, etsmc.FollowerTable) and len(s.followers.kinds) == 4


@pytest.mark.parametrize("case", TEXT_CASES, ids=lambda case: case.id)
def test_malformed_toml_text(case: TextCase, tmp_path: Path) -> None:
    text = _toml.dumps(base())
    assert case.old in text
    path = tmp_path / "scenario.toml"
    path.write_text(text.replace(case.old, case.new, 1))
    err = _refused(lambda: Scenario.from_toml(path))
    _check(err, case.error, case.field)
    if case.field is None:
        assert "invalid TOML" in str(err) and str(path) in str(err)


def test_the_base_scenario_is_valid() -> None:
    """The mutations are what is wrong: the unmutated base passes every check."""
    scenario = Scenario.from_dict(base())
    assert scenario.check().reachable
    assert scenario.steps == 10**6


def run_all() -> int:
    """Every dict case in this process (for the subprocess test below); the count."""
    for case in CASES:
        try:
            etsmc.simulate(Scenario.from_dict(case.apply()))
        except EtsmcError:
            pass
    return len(CASES)


def test_no_case_crashes_the_interpreter() -> None:
    """All cases in a fresh interpreter: it must exit normally (no abort, no signal)."""
    code = "import sys; sys.path.insert(0, '.'); import test_malformed as t; print(t.run_all())"
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == [str(len(CASES))]


# ----------------------------------------------------------------------------- the tree


def test_each_exception_is_raised_where_documented() -> None:
    small = presets.sinha2017(dt=1e-3, t_end=0.5)
    with pytest.raises(ConfigError) as config:
        etsmc.simulate(small.with_overrides({"controller.tau": 1.5}))
    assert type(config.value) is ConfigError and config.value.field == "controller.tau"
    assert str(config.value).startswith("controller.tau: ")
    with pytest.raises(GraphError) as graph:
        etsmc.simulate(small.with_overrides({"graph.pinning": [1.0, 0.0, 0.0, 0.0]}))
    assert graph.value.field == "graph" and list(graph.value.unreachable) == [2, 3, 4]
    with pytest.raises(ExpressionError) as expr:
        etsmc.simulate(small.with_overrides({"followers[2].dynamics": "0.1*sin(x) + $"}))
    assert expr.value.field == "followers[2].dynamics" and expr.value.column == len("0.1*sin(x) + $")
    # Raised in Python (shape checks) and in Rust (values): the same class, .field set.
    with pytest.raises(ConfigError) as shape:
        Scenario.from_dict({**base(), "simulation": {"t_end": 1.0, "dt": "small"}})
    assert shape.value.field == "simulation.dt" and isinstance(shape.value, ValueError)


def test_a_non_finite_state_returns_the_partial_run() -> None:
    # A drift that is infinite at t = 1 (an RK4 stage time of step 999 -> 1000).
    s = presets.sinha2017(dt=1e-3, t_end=2.0).with_overrides({"followers[3].dynamics": "1/(1 - t)"})
    with pytest.raises(etsmc.SimulationError) as info:
        etsmc.simulate(s)
    err = info.value
    assert isinstance(err, EtsmcError) and not isinstance(err, ValueError)
    assert err.agent == 3 and err.t == pytest.approx(1.0) and not math.isfinite(err.value)
    assert str(err).startswith("state of agent 3 became")
    partial = etsmc.Result(err.partial, s)
    traj = partial.trajectory
    assert traj is not None and traj.height > 5 and traj["t"].max() < err.t
    assert traj.filter(traj["agent"] == 3)["x"].is_finite().all()
    assert partial.events is not None and partial.summary().height == 4


def test_a_non_finite_state_names_the_dynamics_and_a_likely_cause() -> None:
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    with pytest.raises(etsmc.SimulationError) as nan:
        # x(0) = -7: log(x - 10) is NaN at t = 0.
        etsmc.simulate(base.with_overrides({"followers[2].dynamics": "log(x - 10)", "controller.law": "cancel"}))
    message = str(nan.value)
    assert nan.value.agent == 2 and math.isnan(nan.value.value)
    assert 'follower 2, followers[2].dynamics = "log(x - 10)"' in message
    assert "log or sqrt of a negative number" in message and "cbrt" in message
    with pytest.raises(etsmc.SimulationError) as inf:
        etsmc.simulate(base.with_overrides({"leader.dynamics": "x^2*1e300", "leader.x0": 1.0}))
    message = str(inf.value)
    assert inf.value.agent == 0 and math.isinf(inf.value.value)
    assert 'the leader (agent 0), leader.dynamics = "x^2*1e300"' in message and "smaller dt" in message
    # A follower of a table's kind is named with its kind.
    swarm = etsmc.generators.swarm(50, t_end=0.01, seed=3)
    kinds = list(swarm.followers.kinds)
    kinds[1] = etsmc.FollowerKind(dynamics="sqrt(x - 100)")
    bad = dataclasses.replace(
        swarm,
        followers=etsmc.FollowerTable(kinds=kinds, kind=swarm.followers.kind, x0=swarm.followers.x0),
    )
    with pytest.raises(etsmc.SimulationError) as kind:
        etsmc.simulate(bad)
    first = int(np.flatnonzero(swarm.followers.kind == 1)[0]) + 1
    assert 'followers.kinds[1].dynamics = "sqrt(x - 100)"' in str(kind.value)
    assert kind.value.agent == first


# Under the centralized laws every control uses every follower's drift (H^-1), so one
# follower's NaN reaches every follower within the step; the error still names the
# follower whose own expression failed: the one broken here, whatever the law.
@pytest.mark.parametrize("law", ["paper", "cancel", "local"])
@pytest.mark.parametrize("broken", [2, 3])
def test_a_non_finite_state_names_the_follower_whose_dynamics_failed(law: str, broken: int) -> None:
    # x(0) = -7, 4 for followers 2, 3: log(x - 10) is NaN at t = 0.
    overrides: dict[str, object] = {f"followers[{broken}].dynamics": "log(x - 10)", "controller.law": law}
    if law == "local":
        overrides["trigger.signal"] = "sigma"  # followers 3 and 4 are not pinned
    with pytest.raises(etsmc.SimulationError) as nan:
        etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.1).with_overrides(overrides))
    message = str(nan.value)
    assert nan.value.agent == broken and math.isnan(nan.value.value), message
    assert f'follower {broken}, followers[{broken}].dynamics = "log(x - 10)" gives NaN at t = 0' in message
    assert "may be another agent's" not in message


@pytest.mark.parametrize("law", ["paper", "local"])
def test_a_non_finite_state_shows_the_definition_the_dynamics_use(law: str) -> None:
    # [definitions] q = "log(x - 10)", followers[2].dynamics = "q".
    overrides: dict[str, object] = {
        "definitions.q": "log(x - 10)",
        "followers[2].dynamics": "q",
        "controller.law": law,
    }
    if law == "local":
        overrides["trigger.signal"] = "sigma"
    with pytest.raises(etsmc.SimulationError) as nan:
        etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.1).with_overrides(overrides))
    message = str(nan.value)
    assert nan.value.agent == 2, message
    assert 'followers[2].dynamics = "q" (definitions.q = "log(x - 10)")' in message


def test_a_rust_panic_becomes_etsmc_error() -> None:
    with pytest.raises(EtsmcError) as info:
        etsmc._etsmc._panic_for_tests("boom at the core")
    assert type(info.value) is EtsmcError
    assert "internal error (Rust panic): boom at the core" in str(info.value)
    # The interpreter is fine afterwards.
    assert etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.1)).steps == 100


def test_errors_docstring_examples() -> None:
    import doctest

    import etsmc.errors

    failed, attempted = doctest.testmod(etsmc.errors)
    assert attempted > 0 and failed == 0


# ----------------------------------------------------------------------------- memory budget


def test_a_run_above_the_memory_budget_is_refused_before_it_starts() -> None:
    big = presets.sinha2017(dt=1e-4, t_end=100.0)  # full recording: ~400 MiB estimated
    estimate = etsmc._etsmc.estimate(big._spec)
    parts = ("trajectory_bytes", "events_bytes_max", "working_bytes")
    assert estimate["total_bytes"] == sum(estimate[k] for k in parts)
    assert estimate["trajectory_bytes"] == (10**6 + 1) * 5 * (12 + 32)  # t, agent, x, e, sigma, u per row
    # The run's log: agent, k, step, iet_steps u32; s, g, u f64; reason u8: 41 bytes per
    # event; t and iet f64 computed when the result is made: 16; the frame's iet_steps
    # (i32) with its and iet's validity bitmaps: 5; 4 followers at every one of the
    # 10^6 + 1 grid times. The summary's median copies the inter-event times of one chunk
    # of followers per thread (here all 4: 8 bytes an event), with 40 bytes per follower
    # for its indices and results.
    rows = 4 * (10**6 + 1)
    assert estimate["events_bytes_max"] == rows * (4 + 4 + 4 + 4 + 8 + 8 + 8 + 1 + 16 + 5) + rows * 8 + 4 * 40
    # Refused before any step: the same run with a drift that is infinite at its first
    # stage (it would stop with a SimulationError at t = 1e-4) gets the budget's error.
    doomed = big.with_overrides({"followers[3].dynamics": "1/(t - 0.00005)"})
    with pytest.raises(ConfigError, match="memory_budget"):
        etsmc.simulate(doomed, memory_budget=64 * 2**20)
    with pytest.raises(etsmc.SimulationError) as failed:
        etsmc.simulate(doomed, record="summary")
    assert failed.value.t == pytest.approx(1e-4)  # the first step
    with pytest.raises(ConfigError) as info:
        etsmc.simulate(big, memory_budget=64 * 2**20)
    err = info.value
    assert err.field == "memory_budget"
    message = str(err)
    assert message.startswith("memory_budget: ")
    assert f"{estimate['total_bytes'] / 2**20:.1f} MiB" in message and "64.0 MiB" in message
    for option in ("record_every", "events", "summary"):
        assert option in message
    # What the message suggests works.
    assert etsmc.simulate(big.with_overrides(t_end=5.0), record="summary", memory_budget=2**16).steps == 50_000
    assert etsmc._etsmc.estimate(big.with_overrides(record="summary")._spec)["total_bytes"] < 2**16
    with pytest.raises(ConfigError, match="memory_budget"):
        etsmc.simulate(big, record_every=10, memory_budget=64 * 2**20)  # the event log alone is too big
    # No budget: no refusal (short run).
    assert etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.1), memory_budget=None).steps == 100


@pytest.mark.parametrize("budget", [-1, 1.5, "lots", True])
def test_a_bad_memory_budget_is_a_config_error(budget: Any) -> None:
    with pytest.raises(ConfigError) as info:
        etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.1), memory_budget=budget)
    assert info.value.field == "memory_budget"


def test_the_default_budget_is_half_the_available_memory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from etsmc import _memory

    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       16384000 kB\nMemFree:  1000 kB\nMemAvailable:    8192000 kB\n")
    assert _memory.available_bytes(str(meminfo)) == 8192000 * 1024
    assert _memory.available_bytes(str(tmp_path / "missing")) is None
    meminfo.write_text("MemTotal: 1 kB\n")  # an old kernel without MemAvailable
    assert _memory.available_bytes(str(meminfo)) is None
    real = _memory.available_bytes()
    if real is not None:
        assert _memory.resolve_budget("auto") == pytest.approx(real / 2, rel=0.2)
    monkeypatch.setattr(_memory, "available_bytes", lambda meminfo="": None)
    assert _memory.resolve_budget("auto") is None  # unknown: no limit
    monkeypatch.setattr(_memory, "available_bytes", lambda meminfo="": 2**20)
    with pytest.raises(ConfigError, match="memory_budget"):  # "auto" is the default of simulate()
        etsmc.simulate(presets.sinha2017(dt=1e-4, t_end=10.0))


# ----------------------------------------------------------------------------- the command


def test_cli_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from etsmc import cli

    with pytest.raises(SystemExit) as help_exit:
        cli.main(["--help"])
    assert help_exit.value.code == 0
    text = capsys.readouterr().out
    for line in ("exit codes:", "0    success", "1    `check` found followers", "2    an error", "130  interrupted"):
        assert line in text
    path = tmp_path / "s.toml"
    path.write_text(_toml.dumps(Case("x", ConfigError, None, (SIM, "dt"), -1.0).apply()))
    for command in (["run", str(path), "--out", str(tmp_path / "o")], ["check", str(path)]):
        assert cli.main(command) == 2
        err = capsys.readouterr().err
        assert err == "error: simulation.dt: must be finite, > 0 and <= t_end = 100, got -1\n"
    # Too big for the budget: 2, before any work.
    path.write_text(_toml.dumps({**base(), "simulation": {**BASE["simulation"], "record": "full"}}))
    start = time.perf_counter()
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--memory-budget", "16M"]) == 2
    assert time.perf_counter() - start < 1.0
    assert capsys.readouterr().err.startswith("error: memory_budget: the run may need")
    with pytest.raises(SystemExit) as bad_size:
        cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--memory-budget", "lots"])
    assert bad_size.value.code == 2
    capsys.readouterr()
    # Any other etsmc error (here an internal one) is 2 as well, one line, no traceback.
    def internal(*args: Any, **kw: Any) -> None:
        etsmc._etsmc._panic_for_tests("oops")

    monkeypatch.setattr(cli, "simulate", internal)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == "error: internal error (Rust panic): oops\n"


_KIND = etsmc.FollowerKind(dynamics="-x")
PYTHON_CASES: list[tuple[str, Callable[[], Any], str]] = [
    ("from_arrays_0_based", lambda: etsmc.Graph.from_arrays([0, 1], [1, 2], [1.0, 1.0], [1, 0]), "graph.edges[0]"),
    ("from_arrays_ragged", lambda: etsmc.Graph.from_arrays([2], [1, 1], [1.0], [1, 0]), "graph.edges"),
    ("from_arrays_pinning", lambda: etsmc.Graph.from_arrays([2], [1], [1.0], [[1, 0]]), "graph.pinning"),
    ("from_adjacency_1d", lambda: etsmc.Graph.from_adjacency([0, 1], [1, 0]), "graph.adjacency"),
    ("from_edges_not_a_list", lambda: etsmc.Graph.from_edges(3, [1, 0]), "graph.edges"),
    ("table_x0_shape", lambda: etsmc.FollowerTable(kinds=[_KIND], kind=[0, 0], x0=[1.0, 2.0, 3.0]), "followers.x0"),
    ("table_kind_floats", lambda: etsmc.FollowerTable(kinds=[_KIND], kind=[0.5], x0=[1.0]), "followers[1].kind"),
    ("table_kinds_type", lambda: etsmc.FollowerTable(kinds=["-x"], kind=[0], x0=[1.0]), "followers.kinds[0]"),
]


@pytest.mark.parametrize(("load", "field"), [c[1:] for c in PYTHON_CASES], ids=[c[0] for c in PYTHON_CASES])
def test_a_part_made_in_python_is_refused_by_the_reader_when_made(load: Callable[[], Any], field: str) -> None:
    """The parts made apart from a scenario (a follower table's and edge columns, a
    ``Graph.from_*``) are refused when they are made, by the reader: ``.field`` and
    ``.path`` as for a scenario."""
    with pytest.raises(ConfigError) as info:
        load()
    _check(info.value, ConfigError, field)
    assert info.value.path is not None


def test_a_trigger_the_graph_refuses_is_named_where_it_was_given() -> None:
    """Follower 3 of the paper's graph is not pinned, so a tracking-error trigger under
    the local law cannot run there: the error names the trigger where it was written
    (the scenario's, a kind's, or the follower's own) and says which follower."""
    local = presets.sinha2017(dt=1e-3, t_end=0.01).with_overrides({"controller.law": "local", "trigger.signal": "sigma"})
    tracking = etsmc.Trigger.periodic(h=0.01)  # its signal is the tracking error
    assert tracking.signal == "tracking"
    with pytest.raises(ConfigError) as err:
        local.with_overrides(trigger=tracking)
    assert err.value.field == "trigger.signal" and err.value.path == ("trigger", "signal")
    assert str(err.value).startswith("trigger.signal: follower 3: a tracking-error trigger needs the leader's state")
    sigma = dataclasses.replace(tracking, signal="sigma")
    own = [dataclasses.replace(f, trigger=sigma) for f in local.followers]
    own[2] = dataclasses.replace(own[2], trigger=tracking)
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(local, trigger=sigma, followers=own)
    assert err.value.field == "followers[3].trigger.signal"
    assert str(err.value).startswith("followers[3].trigger.signal: a tracking-error trigger")
    kinds = [etsmc.FollowerKind(dynamics=f.dynamics, trigger=sigma) for f in local.followers]
    kinds[2] = etsmc.FollowerKind(dynamics=local.followers[2].dynamics, trigger=tracking)
    table = etsmc.FollowerTable(kinds=kinds, kind=[0, 1, 2, 3], x0=[f.x0[0] for f in local.followers])
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(local, trigger=sigma, followers=table)
    assert err.value.field == "followers.kinds[2].trigger.signal"
    assert str(err.value).startswith("followers.kinds[2].trigger.signal: follower 3: a tracking-error trigger")
