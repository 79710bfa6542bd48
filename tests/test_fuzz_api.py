"""Property test: no untyped exception from any public entry point.

Arbitrary Python objects (huge and negative integers, NaN and infinities, strings,
bytes, None, nested containers, numpy scalars and arrays, plain objects) go to every
parameter of the public functions and constructors, and to every field of a scenario
(one key of the paper's example, at a random path, via ``Scenario.from_dict``). The
only outcomes allowed are success, or an :class:`etsmc.EtsmcError` that names the
parameter (in its ``.field`` or its message) or the field (the mutated path, a path
under it or above it). The one exception: a first argument of ``simulate`` / ``sweep``
that is not a Scenario is a ``TypeError`` (documented in their docstrings).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import etsmc
from etsmc import analysis, compare, generators, presets
from etsmc import Controller, EdgeColumns, Follower, FollowerKind, FollowerTable, Graph, Leader, Scenario, Trigger

FUZZ = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large],
    derandomize=True,
    database=None,
)


class Opaque:
    """An object etsmc knows nothing about."""

    def __repr__(self) -> str:
        return "Opaque()"


SPECIAL = [
    2**64, 10**400, -(10**400), 2**1100, 2**63, 2**63 - 1, -(2**63) - 1, 2**32, -1, 0, 1, 3,
    True, False, None,
    math.nan, math.inf, -math.inf, -0.0, 0.0, 1e308, -1e308, 5e-324, 1e-2, 0.5,
    "", "x", "nan", "inf", "0", "sin(t)", "sinha2017", "full", "summary", "auto", "\x00", "\ud800",
    b"", b"bytes", bytearray(b"ab"),
    np.int64(-1), np.uint64(2**64 - 1), np.int8(5), np.float64("nan"), np.float32(1.5), np.float64(-np.inf),
    np.bool_(True), np.array(2.0), np.array([1.0, np.nan]), np.array([], dtype=np.int64),
    np.array([[1, 2], [3, 4]]), np.array(["a"]), np.array([1, 2], dtype=np.uint32), np.array([2**63], dtype=np.uint64),
    np.array([1 + 2j]), np.zeros((2, 0)), np.array([None], dtype=object),
    1 + 2j, Opaque(), object, range(3), frozenset({1}), {1, 2},
]  # fmt: skip

ATOMS = st.one_of(
    st.sampled_from(SPECIAL),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.binary(max_size=4),
)
KEYS_IN_TABLES = st.one_of(st.text(max_size=6), st.sampled_from(["rule", "h", "x0", "dt", 1, None]))
OBJECTS = st.recursive(
    ATOMS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.tuples(inner, inner),
        st.dictionaries(KEYS_IN_TABLES, inner, max_size=3),
    ),
    max_leaves=8,
)


def allowed(call: Any, *names: str, type_error_ok: bool = False) -> Any:
    """Runs ``call``: success, or an EtsmcError naming one of ``names``."""
    try:
        return call()
    except etsmc.SimulationError:  # a run that blew up (a huge gain): no field to name
        pass
    except etsmc.EtsmcError as err:
        field = getattr(err, "field", None)
        text = f"{err} {field}"
        # The field, the message, a field above a name (``followers[0]`` for the key
        # ``followers[0].x0``), or in the same table (``leader.dynamics`` when
        # ``leader.x0`` makes m = 2).
        tables = [n.rsplit(".", 1)[0] + "." for n in names if "." in n]
        above = bool(field) and any(n.startswith(str(field)) for n in names)
        beside = bool(field) and any(str(field).startswith(t) for t in tables)
        assert above or beside or any(n in text for n in names), (
            f"{type(err).__name__} names none of {names}: {err!r} (field {field!r})"
        )
    except TypeError as err:
        if not type_error_ok:
            raise
        assert "Scenario" in str(err)
    return None


def base() -> Scenario:
    return presets.sinha2017(dt=1e-2, t_end=0.05)


BASE = base()


def run_small(s: Scenario) -> None:
    """Simulates ``s`` when it is small (summary only)."""
    if s.steps <= 200 and s.n <= 50:
        etsmc.simulate(s, record="summary", memory_budget=None)


# -- simulate and sweep -----------------------------------------------------------

SIMULATE_PARAMS = ["record_every", "record", "threads", "memory_budget"]


@FUZZ
@given(name=st.sampled_from(SIMULATE_PARAMS), value=OBJECTS)
def test_simulate_parameters(name: str, value: Any) -> None:
    allowed(lambda: etsmc.simulate(BASE, **{name: value}), name)


@FUZZ
@given(value=OBJECTS)
def test_simulate_scenario(value: Any) -> None:
    allowed(lambda: etsmc.simulate(value), "scenario", type_error_ok=True)


SWEEP_PARAMS = ["overrides", "progress", "threads", "chunk_size"]


@FUZZ
@given(name=st.sampled_from(SWEEP_PARAMS), value=OBJECTS)
def test_sweep_parameters(name: str, value: Any) -> None:
    kw: dict[str, Any] = {"overrides": [{"controller.K": 5.0}], "progress": False}
    kw[name] = value
    # An override value that names no key of its own: the error is that run's, or a
    # key's; either way an EtsmcError naming the parameter or the key.
    overrides = kw.pop("overrides")
    keys = [str(k) for o in (overrides if isinstance(overrides, list) else []) if isinstance(o, dict) for k in o]
    keys += [str(k) for k in (overrides if isinstance(overrides, dict) else {}) if k != ""]
    allowed(lambda: etsmc.sweep(BASE, overrides, **kw), name, *keys)


@FUZZ
@given(value=OBJECTS)
def test_sweep_scenario(value: Any) -> None:
    allowed(lambda: etsmc.sweep(value, [{}]), "scenario", type_error_ok=True)


KEYS = st.one_of(
    st.sampled_from(
        ["dt", "t_end", "record_every", "record", "settle_tol", "controller.K", "controller.tau", "controller.law",
         "trigger", "trigger.c0", "trigger.rule", "followers[1].x0", "followers[4].offset", "followers[0].x0",
         "followers[9].x0", "graph.pinning", "graph", "leader.x0", "definitions.u0", "followers", "controller",
         "simulation.dt", "nosuch", "trigger.signal", "trigger.min_interval", "leader"]
    ),
    OBJECTS,
)  # fmt: skip


def _frame_ok(frame: Any, n: int) -> None:
    assert frame.height == n
    assert "error" in frame.columns


@FUZZ
@given(key=KEYS, value=OBJECTS, good=st.booleans())
def test_sweep_override_values(key: Any, value: Any, good: bool) -> None:
    """A bad override value or key costs its run only (an error in the frame), or is
    an EtsmcError naming the key."""
    try:
        hash(key)
    except TypeError:
        assume(False)
    runs = [{"controller.K": 5.0}, {key: value}] if good else [{key: value}]
    frame = allowed(lambda: etsmc.sweep(BASE, runs), str(key), "overrides")
    if frame is not None:
        _frame_ok(frame, len(runs))
        if good:
            assert frame["error"][0] is None
    allowed(lambda: BASE.with_overrides({key: value}), str(key), "overrides")


@FUZZ
@given(axes=OBJECTS, kw=st.dictionaries(st.sampled_from(["dt", "controller__K", "x"]), OBJECTS, max_size=2))
def test_grid(axes: Any, kw: dict[str, Any]) -> None:
    keys = [str(k) for k in (axes if isinstance(axes, dict) else {})] + [k.replace("__", ".") for k in kw]
    allowed(lambda: etsmc.grid(axes, **kw), "axes", *keys)


# -- scenario fields --------------------------------------------------------------


def _paths(tree: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for k, v in enumerate(tree):
            out += _paths(v, (*prefix, k))
    return out


BASE_DICT = BASE.to_dict()
PATHS = _paths(BASE_DICT)


def _set(tree: Any, path: tuple[Any, ...], value: Any) -> None:
    for k in path[:-1]:
        tree = tree[k]
    tree[path[-1]] = value


def _as_error_path(path: tuple[Any, ...]) -> tuple[Any, ...]:
    """The path as a ConfigError names it: followers numbered from 1."""
    if len(path) >= 2 and path[0] == "followers" and isinstance(path[1], int):
        return ("followers", path[1] + 1, *path[2:])
    return path


def _related(got: tuple[Any, ...], where: tuple[Any, ...]) -> bool:
    """``got`` is ``where``, above it or under it, or a sibling in its table (a
    leader's x0 of m = 2 makes its one dynamics string the field in error)."""
    n = min(len(got), len(where), max(len(where) - 1, 1))
    return tuple(got[:n]) == tuple(where[:n])


def _text(path: tuple[Any, ...]) -> str:
    out = ""
    for seg in path:
        out += f"[{seg}]" if isinstance(seg, int) else (f".{seg}" if out else str(seg))
    return out


def _deepcopy(tree: Any) -> Any:
    if isinstance(tree, dict):
        return {k: _deepcopy(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_deepcopy(v) for v in tree]
    return tree


@settings(FUZZ, max_examples=400)  # ~50 paths: more draws than the other tests
@given(path=st.sampled_from(PATHS), value=OBJECTS)
def test_scenario_fields(path: tuple[Any, ...], value: Any) -> None:
    data = _deepcopy(BASE_DICT)
    _set(data, path, value)
    where = _as_error_path(path)
    try:
        s = Scenario.from_dict(data)
        run_small(s)
    except etsmc.EtsmcError as err:
        got = tuple(getattr(err, "path", None) or ())
        # Definitions taken away: the expressions using them name what they miss.
        undefined = path[0] == "definitions" and isinstance(err, etsmc.ExpressionError) and "unknown name" in str(err)
        named = _related(got, where) or _text(where) in str(err)
        assert undefined or named or isinstance(err, etsmc.SimulationError), (
            f"mutating {_text(where)} to {value!r:.80}: {type(err).__name__} at {got}: {err}"
        )


# -- the keyword API ----------------------------------------------------------------


def _scenario_kwargs() -> dict[str, Any]:
    return {f: getattr(BASE, f) for f in ("leader", "followers", "graph", "controller", "trigger", "t_end", "dt",
                                          "record_every", "record", "settle_tol", "definitions")}  # fmt: skip


SCENARIO_FIELDS = list(_scenario_kwargs())
# The table each keyword of Scenario(...) fills.
_TABLE = {"t_end": "simulation.t_end", "dt": "simulation.dt", "record_every": "simulation.record_every",
          "record": "simulation.record", "settle_tol": "simulation.settle_tol"}  # fmt: skip


@FUZZ
@given(name=st.sampled_from(SCENARIO_FIELDS), value=OBJECTS)
def test_scenario_keywords(name: str, value: Any) -> None:
    kw = _scenario_kwargs()
    kw[name] = value
    # Without the definitions the expressions using them do not compile: "unknown name".
    also = ("unknown name",) if name == "definitions" else ()
    s = allowed(lambda: Scenario(**kw), _TABLE.get(name, name), name, *also)
    if s is not None:
        allowed(lambda: run_small(s), _TABLE.get(name, name), "graph")


@FUZZ
@given(value=OBJECTS)
def test_from_dict_anything(value: Any) -> None:
    allowed(lambda: Scenario.from_dict(value), "scenario", "simulation", "graph", "leader", "followers", "controller",
            "trigger", "definitions", "data")  # fmt: skip


AGENT_FIELDS = {
    Leader: {"dynamics": "sin(t)", "x0": 0.0},
    Follower: {"dynamics": "-x", "x0": 1.0, "offset": 0.0, "trigger": None},
    Controller: {"law": "cancel", "K": 5.0, "tau": 0.5},
    Trigger: {"rule": "periodic", "params": {"h": 1e-2}, "signal": "tracking", "mode": None, "min_interval": 0.0,
              "max_interval": math.inf, "own": None},
    FollowerKind: {"dynamics": "-x", "disturbance": "0", "trigger": None},
}  # fmt: skip

# Where a part of a scenario ends up, for the field its errors name.
_PLACE = {Leader: "leader", Follower: "followers", Controller: "controller", Trigger: "trigger",
          FollowerKind: "followers"}  # fmt: skip


def _scenario_with(cls: type, obj: Any) -> Scenario:
    if cls is Leader:
        return Scenario(**{**_scenario_kwargs(), "leader": obj})
    if cls is Follower:
        return Scenario(**{**_scenario_kwargs(), "followers": (obj, *BASE.followers[1:])})
    if cls is Controller:
        return Scenario(**{**_scenario_kwargs(), "controller": obj})
    if cls is Trigger:
        return Scenario(**{**_scenario_kwargs(), "trigger": obj})
    table = FollowerTable(kinds=[obj], kind=[0, 0, 0, 0], x0=[1.0, 2.0, 3.0, 4.0])
    return Scenario(**{**_scenario_kwargs(), "followers": table})


@FUZZ
@given(cls=st.sampled_from(list(AGENT_FIELDS)), data=st.data())
def test_parts(cls: type, data: st.DataObject) -> None:
    """Leader, Follower, Controller, Trigger, FollowerKind: constructed with one bad
    keyword (the class holds it), then read as a part of a scenario."""
    name = data.draw(st.sampled_from(list(AGENT_FIELDS[cls])))
    value = data.draw(OBJECTS)
    kw = {**AGENT_FIELDS[cls], name: value}
    obj = allowed(lambda: cls(**kw), name)
    if obj is None:
        return
    repr(obj)
    s = allowed(lambda: _scenario_with(cls, obj), name, "params", "rule", _PLACE[cls], "followers", "graph")
    if s is not None:
        allowed(lambda: run_small(s), name, _PLACE[cls], "followers", "graph")


TRIGGER_METHODS = {
    "sinha2017": {"g1": 0.8, "g2": 0.8, "c0": 1e-4, "c1": 0.2, "beta": 1.0},
    "periodic": {"h": 1e-2},
    "static": {"c0": 1e-2},
    "relative": {"delta": 0.5, "c0": 1e-3},
    "decaying": {"c0": 1e-3, "c1": 1.0, "beta": 1.0},
    "dynamic": {"delta": 0.5, "lambda_": 1.0, "theta": 1.0, "eta0": 0.0},
}
_OPTIONS = ["signal", "mode", "min_interval", "max_interval"]


@FUZZ
@given(rule=st.sampled_from(list(TRIGGER_METHODS)), data=st.data())
def test_trigger_methods(rule: str, data: st.DataObject) -> None:
    kw = dict(TRIGGER_METHODS[rule])
    name = data.draw(st.sampled_from([*kw, *_OPTIONS]))
    kw[name] = data.draw(OBJECTS)
    t = allowed(lambda: getattr(Trigger, rule)(**kw), name)
    if t is None:
        return
    key = "lambda" if name == "lambda_" else name
    allowed(lambda: BASE.with_overrides(trigger=t), key, "trigger")
    allowed(lambda: hash(t), key)


# -- graphs and tables ----------------------------------------------------------------

GRAPH_CALLS = {
    "Graph": (lambda pinning, adjacency, edges: Graph(pinning=pinning, adjacency=adjacency, edges=edges),
              {"pinning": [1.0, 1.0, 0.0, 0.0], "adjacency": None, "edges": [(3, 2, 1.0), (1, 3, 1.0), (4, 3, 1.0)]}),
    "from_edges": (lambda edges, pinning: Graph.from_edges(edges, pinning),
                   {"edges": [(3, 2, 1.0), (1, 3, 1.0), (4, 3, 1.0)], "pinning": [1, 1, 0, 0]}),
    "from_adjacency": (lambda adjacency, pinning: Graph.from_adjacency(adjacency, pinning),
                       {"adjacency": BASE.graph.adjacency, "pinning": [1, 1, 0, 0]}),
    "from_arrays": (lambda i, j, w, pinning: Graph.from_arrays(i, j, w, pinning),
                    {"i": [3, 1, 4], "j": [2, 3, 3], "w": [1.0, 1.0, 1.0], "pinning": [1, 1, 0, 0]}),
    "EdgeColumns": (lambda i, j, w: Graph(pinning=(1.0, 1.0, 0.0, 0.0), edges=EdgeColumns(i, j, w)),
                    {"i": [3, 1, 4], "j": [2, 3, 3], "w": [1.0, 1.0, 1.0]}),
}  # fmt: skip


@FUZZ
@given(which=st.sampled_from(list(GRAPH_CALLS)), data=st.data())
def test_graphs(which: str, data: st.DataObject) -> None:
    make, defaults = GRAPH_CALLS[which]
    kw = dict(defaults)
    name = data.draw(st.sampled_from(list(kw)))
    kw[name] = data.draw(OBJECTS)
    g = allowed(lambda: make(**kw), name, "graph", "edges")
    if g is None:
        return
    allowed(lambda: (g == g, hash(g), repr(g)), name, "graph", "edges")
    s = allowed(lambda: BASE.with_overrides(graph=g), name, "graph", "edges")
    if s is not None:
        allowed(lambda: run_small(s), "graph")


@FUZZ
@given(value=OBJECTS, weight=st.one_of(st.just("weight"), OBJECTS))
def test_from_networkx(value: Any, weight: Any) -> None:
    nx = pytest.importorskip("networkx")
    g = nx.DiGraph()
    g.add_edges_from([(0, 1), (1, 2)])
    g.add_edge(2, 1, weight=value)
    allowed(lambda: Graph.from_networkx(g, weight=weight), "graph", "weight", "edges", "pinning")
    allowed(lambda: Graph.from_networkx(value), "graph")


TABLE_DEFAULTS = {"kinds": [FollowerKind(dynamics="-x")], "kind": [0, 0, 0, 0], "x0": [1.0, 2.0, 3.0, 4.0],
                  "offset": 0.0}  # fmt: skip


@FUZZ
@given(name=st.sampled_from(list(TABLE_DEFAULTS)), value=OBJECTS)
def test_follower_table(name: str, value: Any) -> None:
    kw = {**TABLE_DEFAULTS, name: value}
    # N comes from ``kind``: a wrong one is reported at the column of the wrong length.
    t = allowed(lambda: FollowerTable(**kw), name, *(("followers.",) if name == "kind" else ()))
    if t is None:
        return
    s = allowed(lambda: Scenario(**{**_scenario_kwargs(), "followers": t}), name, "followers", "graph")
    if s is not None:
        allowed(lambda: run_small(s), "followers", "graph")


# -- generators, analysis, compare ------------------------------------------------------

SWARM = {"n": 4, "law": "local", "trigger": None, "dt": 1e-2, "t_end": 0.05, "seed": 0, "extra_edges": None,
         "pinned": None, "weights": "unit", "x0_range": (-10.0, 10.0), "disturbance": "0",
         "record": "summary"}  # fmt: skip
GRAPH_GEN = {"n": 4, "extra_edges": None, "pinned": None, "weights": "unit", "seed": 0}
# Where a swarm's keyword ends up in its scenario.
_SWARM_FIELD = {"law": "controller.law", "dt": "simulation.dt", "t_end": "simulation.t_end",
                "record": "simulation.record", "disturbance": "disturbance", "trigger": "trigger"}  # fmt: skip


@FUZZ
@given(name=st.sampled_from(list(SWARM)), value=OBJECTS, graph_only=st.booleans())
def test_generators(name: str, value: Any, graph_only: bool) -> None:
    # Sizes that are valid but slow to draw are not this test's business (above 2**40
    # they are refused, and a graph that does not fit in memory is a ConfigError).
    if name in ("n", "extra_edges", "pinned") and isinstance(value, (int, np.integer)):
        assume(not 10**4 < value < 2**41)
    if graph_only and name in GRAPH_GEN:
        allowed(lambda: generators.random_reachable_graph(**{**GRAPH_GEN, name: value}), name)
        return
    s = allowed(lambda: generators.swarm(**{**SWARM, name: value}), name, _SWARM_FIELD.get(name, name))
    if s is not None:
        allowed(lambda: run_small(s), name, _SWARM_FIELD.get(name, name))


_EVENTS = etsmc.simulate(BASE, record="full")
ANALYSIS = {
    "inter_event_stats": (analysis.inter_event_stats, {"events": _EVENTS.events}),
    "events_per_step": (analysis.events_per_step, {"events": _EVENTS.events, "steps": 5}),
    "savings_vs_periodic": (analysis.savings_vs_periodic, {"events": _EVENTS.events, "steps": 5}),
    "event_rate": (analysis.event_rate, {"events": _EVENTS.events, "window_steps": 2, "dt": 1e-2, "steps": None}),
    "settling_time": (analysis.settling_time, {"trajectory": _EVENTS.trajectory, "tol": 1e-2}),
    "zeno_diagnosis": (analysis.zeno_diagnosis, {"scenario": BASE, "rtol": 0.05}),
}


@FUZZ
@given(which=st.sampled_from(list(ANALYSIS)), data=st.data())
def test_analysis(which: str, data: st.DataObject) -> None:
    fn, defaults = ANALYSIS[which]
    name = data.draw(st.sampled_from(list(defaults)))
    kw = {**defaults, name: data.draw(OBJECTS)}
    allowed(lambda: fn(**kw), name)


COMPARE = {"scenario": BASE, "triggers": {"periodic": {"h": [1e-2]}}, "dt": None, "t_end": None, "law": None,
           "case": "nominal", "signal": "tracking", "threads": None, "progress": False}  # fmt: skip


@settings(FUZZ, max_examples=60)
@given(name=st.sampled_from(list(COMPARE)), value=OBJECTS)
def test_compare_triggers(name: str, value: Any) -> None:
    kw = {**COMPARE, name: value}
    if name == "case":
        kw["scenario"] = None
        kw["dt"], kw["t_end"] = 1e-2, 0.05
    allowed(lambda: compare.compare_triggers(**kw), name, *(_SWARM_FIELD.get(name, name),))


# -- the red-team cases ------------------------------------------------------------------


def test_huge_numbers_in_keyword_api() -> None:
    kw = _scenario_kwargs()
    with pytest.raises(etsmc.ConfigError) as err:
        Scenario(**{**kw, "followers": (Follower(dynamics="-x", x0=2**1100), *BASE.followers[1:])})
    assert err.value.field == "followers[1].x0"
    with pytest.raises(etsmc.ConfigError) as err:
        Scenario(**{**kw, "t_end": 10**400})
    assert err.value.field == "simulation.t_end"
    with pytest.raises(etsmc.ConfigError) as err:
        Scenario(**{**kw, "leader": Leader(dynamics="0", x0=2**1100)})
    assert err.value.field == "leader.x0"


def test_sweep_keeps_good_runs() -> None:
    frame = etsmc.sweep(BASE, [{"controller.K": 5.0}, {"controller.K": 10**400}])
    assert frame["error"][0] is None and frame["events_total"][0] is not None
    assert "controller.K" in frame["error"][1]
    assert frame["controller.K"].to_list() == [5.0, None]


def test_generator_too_large_for_memory() -> None:
    from etsmc import _memory

    available = _memory.available_bytes()
    if available is None:
        pytest.skip("no MemAvailable here")
    n = min(2**40, available // 20)
    with pytest.raises(etsmc.ConfigError) as err:
        generators.random_reachable_graph(n)
    assert err.value.field == "n" and "GiB" in str(err.value)


def test_generator_arguments() -> None:
    for kw, field in [({"seed": -1}, "seed"), ({"seed": math.nan}, "seed"), ({"x0_range": (math.nan, 1)}, "x0_range"),
                      ({"x0_range": (2.0, 1.0)}, "x0_range"), ({"weights": ("a", 1)}, "weights")]:  # fmt: skip
        with pytest.raises(etsmc.ConfigError) as err:
            generators.swarm(4, **kw)
        assert err.value.field == field and field in str(err.value)


def test_sweep_huge_integers() -> None:
    frame = etsmc.sweep(BASE, [{"record_every": 2**64}])
    assert frame.height == 1 and "record_every" in frame["error"][0]
    frame = etsmc.sweep(BASE, {"record_every": [5, 2**63]})
    assert frame["error"][0] is None
    assert "record_every" in frame["error"][1]


def test_sweep_keeps_its_frame_for_text_polars_cannot_hold() -> None:
    frame = etsmc.sweep(BASE, [{"controller.K": 5.0}, {"dt": "\ud800"}, {"\ud800": 1}])
    assert frame.height == 3 and frame["error"][0] is None
    assert "simulation.dt" in frame["error"][1] and "UTF-8" in frame["error"][2]


# What the fuzzer found, each once (derandomized runs need not draw them again).
FOUND = [
    (lambda: etsmc.sweep(BASE, 2**64), "overrides"),
    (lambda: etsmc.sweep(BASE, np.array(2.0)), "overrides"),
    (lambda: etsmc.sweep(BASE, [2**64]), "overrides[0]"),
    (lambda: etsmc.sweep(BASE, {"": 1}), "overrides"),
    (lambda: etsmc.sweep(BASE, [{}], chunk_size=-(10**400)), "chunk_size"),
    (lambda: etsmc.sweep(BASE, [{2**64: []}]), "overrides"),
    (lambda: etsmc.grid(2**64), "axes"),
    (lambda: etsmc.grid({"dt": np.array(2.0)}), "dt"),
    (lambda: Graph.from_adjacency(("", b"\x80"), [1]), "graph.adjacency[0]"),
    (lambda: Graph.from_edges([(2, 1, 1.0)], (2**64, np.array([1.0, np.nan]))), "graph.pinning[0]"),
    (lambda: Graph.from_edges(2**64, [1, 0]), "graph.edges"),
    (lambda: Graph.from_arrays(("", b"\x80"), [1], [1.0], [1, 0]), "graph.edges.i[0]"),
    (lambda: Graph.from_networkx([]), "graph"),
    (lambda: FollowerTable(kinds=[FollowerKind(dynamics="-x")], kind=(2**64, np.array([1.0])), x0=[1.0]),
     "followers[1].kind"),
    (lambda: generators.swarm(4, seed=None), "seed"),
    (lambda: Scenario(**{**_scenario_kwargs(), "followers": np.array([1.0, 2.0])}), "followers"),
    (lambda: analysis.event_rate(_EVENTS.events, 2**63, dt=1e-2), "window_steps"),
    (lambda: analysis.zeno_diagnosis(BASE, rtol=[1.0]), "rtol"),
    (lambda: analysis.events_per_step(None, 5), "events"),
    (lambda: compare.compare_triggers(BASE, 2**64), "triggers"),
    (lambda: compare.compare_triggers(BASE, {"periodic": {"h": ["a"]}}), "triggers"),
]  # fmt: skip


@pytest.mark.parametrize(("call", "field"), FOUND)
def test_found_by_the_fuzzer(call: Any, field: str) -> None:
    with pytest.raises(etsmc.ConfigError) as err:
        call()
    assert err.value.field == field


def test_graph_and_trigger_holding_refused_values_compare_and_hash() -> None:
    g = Graph(pinning=(1.0,), edges=[{}])
    assert g == Graph(pinning=(1.0,), edges=[{}]) and isinstance(hash(g), int)
    t = Trigger(rule="periodic", params={"h": []})
    assert t == Trigger(rule="periodic", params={"h": []}) and isinstance(hash(t), int)
    assert Trigger(rule="periodic", min_interval=0).min_interval == 0.0
