"""Followers as a FollowerTable and edges as EdgeColumns: the same scenario as the lists
they stand for (same frames to the last bit), clear errors for bad columns, and no
per-follower objects on the way to the compiled module."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import etsmc
from etsmc import FollowerKind, FollowerTable, Graph, Scenario, Trigger, presets
from etsmc.graph import EdgeColumns

N = 300


def table_scenario(m: int = 1, *, record: str = "full") -> Scenario:
    """A swarm of three kinds (one with its own trigger) on a ring with chords."""
    if m == 1:
        kinds = [
            FollowerKind(dynamics="0.1*sin(x) + cos(2*pi*t)"),
            FollowerKind(dynamics="-x*cos(t) - sin(x)", disturbance="0.05*sin(3*t)"),
            FollowerKind(dynamics="sin(x) + cos(exp(-x*t))", trigger=Trigger.periodic(4e-3, signal="sigma")),
        ]
        leader = presets.sinha2017().leader
    else:
        kinds = [
            FollowerKind(dynamics=["x[1]", "-sin(x[0]) - 0.2*x[1]"]),
            FollowerKind(dynamics=["-x[0] + x[1]", "atan2(x[0], 2 + x[1]) - x[1]"], disturbance=["0", "0.1*cos(t)"]),
        ]
        leader = etsmc.Leader(dynamics=["x[1]", "-x[0]"], x0=[0.0, 1.0])
    rng = np.random.default_rng(7)
    i = np.arange(2, N + 1)
    j = np.concatenate([i[:-1] - 1, [1]])
    chords = np.arange(5, N + 1, 5)
    i, j = np.concatenate([i, chords]), np.concatenate([j, chords // 2])
    w = rng.uniform(0.5, 1.5, i.size)
    pinning = np.zeros(N)
    pinning[::25] = 1.0
    table = FollowerTable(
        kinds=kinds,
        kind=(np.arange(N) ** 2 + 3 * np.arange(N)) % 7 % len(kinds),
        x0=rng.uniform(-9, 9, (N, m)) if m > 1 else rng.uniform(-9, 9, N),
        offset=rng.uniform(-1, 1, (N, m)),
    )
    return Scenario(
        leader=leader,
        followers=table,
        graph=Graph.from_arrays(i, j, w, pinning),
        controller=etsmc.Controller(law="local", K=15.0, tau=0.5),
        trigger=Trigger.sinha2017(g1=0.8, g2=0.8, c0=1e-4, c1=0.2499, beta=1.0, signal="sigma", mode="gap"),
        t_end=0.2,
        dt=1e-3,
        record=record,
        definitions=presets.sinha2017().definitions if m == 1 else {},
    )


def as_lists(s: Scenario) -> Scenario:
    """The same scenario with a tuple of Follower objects and an edge list."""
    followers = tuple(
        etsmc.Follower(
            dynamics=s.followers.kinds[int(k)].dynamics,
            x0=tuple(s.followers.x0[q]),
            offset=tuple(s.followers.offset[q]),
            disturbance=s.followers.kinds[int(k)].disturbance,
            trigger=s.followers.kinds[int(k)].trigger,
        )
        for q, k in enumerate(s.followers.kind)
    )
    edges = [(int(a), int(b), float(c)) for a, b, c in zip(s.graph.edges.i, s.graph.edges.j, s.graph.edges.w, strict=True)]
    return dataclasses.replace(s, followers=followers, graph=Graph.from_edges(edges, s.graph.pinning))


@pytest.mark.parametrize("m", [1, 2])
def test_a_table_runs_as_the_lists_it_stands_for(m: int) -> None:
    table = table_scenario(m)
    lists = as_lists(table)
    assert isinstance(lists.followers, tuple) and not isinstance(lists.graph.edges, EdgeColumns)
    a, b = etsmc.simulate(table), etsmc.simulate(lists)
    assert a.events.height > 2 * N  # triggers fire after the first sample
    assert a.trajectory.equals(b.trajectory)
    assert a.events.equals(b.events)
    assert a.summary().equals(b.summary())
    if m == 1:
        # Kind 2's periodic trigger (h = 4 dt) fires at t = 0, 4 dt, ..., 0.2: 51 times.
        first = int(np.flatnonzero(table.followers.kind == 2)[0]) + 1
        assert a.summary().row(first - 1, named=True)["events"] == 51


def test_a_table_is_a_sequence_of_followers() -> None:
    s = table_scenario(2)
    t = s.followers
    assert len(t) == N and t.m == 2 and s.n == N
    q = 41
    f = t[q]
    k = t.kinds[int(t.kind[q])]
    assert f.dynamics == k.dynamics and f.disturbance == k.disturbance
    assert f.x0 == tuple(t.x0[q]) and f.offset == tuple(t.offset[q])
    assert t[-1] == t[N - 1] and t[1:3] == (t[1], t[2])
    assert t == tuple(t) and tuple(t) == t
    assert s == as_lists(s) and hash(t) == hash(FollowerTable(kinds=t.kinds, kind=t.kind, x0=t.x0, offset=t.offset))
    with pytest.raises(IndexError):
        t[N]
    with pytest.raises(AttributeError):
        t.x0 = t.x0
    with pytest.raises(ValueError):
        t.x0[0, 0] = 1.0  # the columns are read-only


def test_the_columns_reach_the_module_as_arrays() -> None:
    desc = table_scenario(2).to_dict()
    fol, edges = desc["followers"], desc["graph"]["edges"]
    assert fol["kind"].dtype == np.uint32 and fol["x0"].dtype == np.float64
    assert fol["x0"].shape == (2 * N,) and len(fol["kinds"]) == 2
    assert edges["i"].dtype == np.uint32 and edges["w"].dtype == np.float64
    assert isinstance(desc["graph"]["pinning"], np.ndarray)


def test_overrides_keep_the_columns_unless_they_touch_them() -> None:
    s = table_scenario()
    k = s.with_overrides({"controller.K": 9.0, "trigger.c0": 2e-4})
    assert k.controller.K == 9.0 and k.trigger.params["c0"] == 2e-4
    assert k.followers is s.followers and k.graph is s.graph
    moved = s.with_overrides({"followers[3].x0": 5.0})
    assert moved.followers[2].x0 == (5.0,) and moved.followers[3] == s.followers[3]
    frames = etsmc.sweep(s, [{"controller.K": 9.0}, {"controller.K": 12.0}])
    assert frames["error"].is_null().all()


def test_a_scenario_file_round_trip_gives_the_same_scenario() -> None:
    s = table_scenario()
    back = Scenario.from_dict(s.to_dict())
    assert back == s
    assert etsmc.simulate(back, record="summary").summary().equals(etsmc.simulate(s, record="summary").summary())


KINDS = [FollowerKind(dynamics="-x"), FollowerKind(dynamics="sin(x)")]


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: FollowerTable(kinds=[], kind=[0], x0=[1.0]), "followers.kinds"),
        (lambda: FollowerTable(kinds=["-x"], kind=[0], x0=[1.0]), "followers.kinds[0]"),
        (
            lambda: FollowerTable(kinds=[KINDS[0], FollowerKind(dynamics=["x[1]", "x[0]"])], kind=[0], x0=[1.0]),
            "followers.kinds[1].dynamics",
        ),
        (lambda: FollowerTable(kinds=KINDS, kind=[0, 2, 1], x0=[1.0, 2.0, 3.0]), "followers[2].kind"),
        (lambda: FollowerTable(kinds=KINDS, kind=[0, -1], x0=[1.0, 2.0]), "followers[2].kind"),
        (lambda: FollowerTable(kinds=KINDS, kind=[0.5, 1.0], x0=[1.0, 2.0]), "followers[1].kind"),
        (lambda: FollowerTable(kinds=KINDS, kind=[], x0=[]), "followers"),
        (lambda: FollowerTable(kinds=KINDS, kind=[0, 1], x0=[1.0, 2.0, 3.0]), "followers.x0"),
        (lambda: FollowerTable(kinds=KINDS, kind=[0, 1], x0=["a", "b"]), "followers[1].x0"),
        (lambda: FollowerTable(kinds=KINDS, kind=[0, 1], x0=[1.0, 2.0], offset=[0.0]), "followers.offset"),
        (lambda: EdgeColumns([2, 3], [1], [1.0, 1.0]), "graph.edges"),
        (lambda: EdgeColumns([2, -3], [1, 1], [1.0, 1.0]), "graph.edges.i[1]"),
        (lambda: EdgeColumns([2, 0], [1, 1], [1.0, 1.0]), "graph.edges[1]"),  # followers are 1..N
        (lambda: EdgeColumns([2.5], [1], [1.0]), "graph.edges.i[0]"),
        (lambda: EdgeColumns([2], [1], ["x"]), "graph.edges.w[0]"),
    ],
)
def test_bad_columns_are_refused_with_the_field(make, field) -> None:
    """Refused by the reader when the columns are made (or, for what needs the rest of
    the scenario, when they are put into one), by their place there."""
    with pytest.raises(etsmc.ConfigError) as err:
        part = make()
        s = table_scenario()
        if isinstance(part, EdgeColumns):
            dataclasses.replace(s, graph=Graph(pinning=s.graph.pinning, edges=part))
        else:
            dataclasses.replace(s, followers=part, graph=Graph(pinning=[1.0] * max(len(part), 1)))
    assert err.value.field == field


BAD_TABLES = [
    {"kind": [0, 1], "x0": [1.0, 2.0, 3.0]},
    {"kind": [0, 1], "x0": [1.0, float("nan")]},
    {"kind": [0, 5], "x0": [1.0, 2.0]},
    {"kind": [0, -1], "x0": [1.0, 2.0]},
    {"kind": [0, 0.5], "x0": [1.0, 2.0]},
    {"kind": [0, 1], "x0": ["a", 2.0]},
    {"kind": [0, 1], "x0": [1.0, 2.0], "offset": [0.0, 0.0, 0.0]},
    {"kind": [0, 1], "x0": [1.0, 2.0], "offset": "far"},
    {"kind": "01", "x0": [1.0, 2.0]},
]


@pytest.mark.parametrize("columns", BAD_TABLES, ids=range(len(BAD_TABLES)))
def test_a_table_made_in_python_gets_the_error_of_the_same_table_in_a_file(columns) -> None:
    """One reader for both: ``FollowerTable(...)`` and the same columns in a scenario's
    dict raise the same class, field and message (nothing is checked in Python)."""
    with pytest.raises(etsmc.ConfigError) as made:
        FollowerTable(kinds=KINDS, **columns)
    data = presets.sinha2017().to_dict()
    data["followers"] = {"kinds": [k.to_dict() for k in KINDS], **columns}
    data["graph"] = {"pinning": [1.0, 1.0]}
    with pytest.raises(etsmc.ConfigError) as read:
        Scenario.from_dict(data)
    assert (type(made.value), made.value.field, str(made.value)) == (type(read.value), read.value.field, str(read.value))
    assert made.value.path == read.value.path


BAD_KINDS = [
    [FollowerKind(dynamics="-x"), FollowerKind(dynamics=["-x", "-x"])],
    [FollowerKind(dynamics="-x"), FollowerKind(dynamics="-x", disturbance=["0", "0"])],
    [FollowerKind(dynamics="-x"), FollowerKind(dynamics=5)],  # type: ignore[arg-type]
]


@pytest.mark.parametrize("kinds", BAD_KINDS, ids=range(len(BAD_KINDS)))
def test_a_kind_of_another_dimension_is_refused_when_the_table_is_made(kinds) -> None:
    """A kind's expressions of another length than m (the first kind's) are refused by
    ``FollowerTable(...)`` with the error the same table in a scenario's dict gets."""
    columns = {"kind": [0, 1], "x0": [1.0, 2.0]}
    data = presets.sinha2017().to_dict()
    assert np.size(data["leader"]["x0"]) == kinds[0].m == 1
    data["followers"] = {"kinds": [k.to_dict() for k in kinds], **columns}
    data["graph"] = {"pinning": [1.0, 1.0]}
    with pytest.raises(etsmc.ConfigError) as read:
        Scenario.from_dict(data)
    assert read.value.field.startswith("followers.kinds[1].")
    with pytest.raises(etsmc.ConfigError) as made:
        FollowerTable(kinds=kinds, **columns)
    assert (type(made.value), made.value.field, str(made.value)) == (type(read.value), read.value.field, str(read.value))


BAD_EDGES = [
    ([2, 3], [1], [1.0, 1.0]),
    ([2, 0], [1, 1], [1.0, 1.0]),
    ([2, -3], [1, 1], [1.0, 1.0]),
    ([2.5], [1], [1.0]),
    ([2], [1], ["x"]),
    ([2], [0], [1.0]),
]


@pytest.mark.parametrize(("i", "j", "w"), BAD_EDGES, ids=range(len(BAD_EDGES)))
def test_edge_columns_get_the_error_of_the_same_columns_in_a_file(i, j, w) -> None:
    with pytest.raises(etsmc.ConfigError) as made:
        EdgeColumns(i, j, w)
    data = presets.sinha2017().to_dict()
    data["graph"] = {"edges": {"i": i, "j": j, "w": w}, "pinning": [1.0, 0.0, 0.0, 0.0]}
    with pytest.raises(etsmc.ConfigError) as read:
        Scenario.from_dict(data)
    assert (made.value.field, str(made.value), made.value.path) == (read.value.field, str(read.value), read.value.path)
    assert "0-based" in str(made.value) or 0 not in (*i, *j)


def test_the_module_checks_values_of_the_columns() -> None:
    """Values of the columns are the reader's: refused when the scenario is made."""
    s = table_scenario()
    nan = np.array(s.followers.x0)
    nan[6, 0] = np.nan
    with pytest.raises(etsmc.ConfigError) as err:
        dataclasses.replace(
            s, followers=FollowerTable(kinds=s.followers.kinds, kind=s.followers.kind, x0=nan, offset=s.followers.offset)
        )
    assert err.value.field == "followers[7].x0"
    kinds = list(s.followers.kinds)
    kinds[1] = FollowerKind(dynamics="sin(x) + foo")
    with pytest.raises(etsmc.ExpressionError) as err:
        dataclasses.replace(
            s, followers=FollowerTable(kinds=kinds, kind=s.followers.kind, x0=s.followers.x0, offset=s.followers.offset)
        )
    assert err.value.field == "followers.kinds[1].dynamics"
    e = s.graph.edges
    with pytest.raises(etsmc.ConfigError) as err:
        dataclasses.replace(
            s, graph=Graph.from_arrays(np.append(e.i, N + 1), np.append(e.j, 1), np.append(e.w, 1.0), s.graph.pinning)
        )
    assert err.value.field == f"graph.edges[{len(e)}]"
    with pytest.raises(etsmc.ConfigError) as err:
        dataclasses.replace(s, graph=Graph.from_arrays(e.i, e.j, -np.asarray(e.w), s.graph.pinning))
    assert err.value.field == "graph.edges[0]"


def test_a_hand_written_table_dict_is_read_too() -> None:
    """The compiled module takes lists where the Python API sends arrays."""
    from etsmc import _etsmc

    s = table_scenario(record="summary")
    desc = s.to_dict()
    fol, g = desc["followers"], desc["graph"]
    desc["followers"] = {**fol, "kind": fol["kind"].tolist(), "x0": fol["x0"].tolist(), "offset": fol["offset"].tolist()}
    desc["graph"] = {**g, "edges": {c: a.tolist() for c, a in g["edges"].items()}, "pinning": g["pinning"].tolist()}
    a = _etsmc.simulate(_etsmc.Spec(desc)).summary_columns()
    b = _etsmc.simulate(s._spec).summary_columns()
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in b)
    desc["followers"]["kind"][3] = 2**33
    with pytest.raises(etsmc.ConfigError) as err:
        _etsmc.Spec(desc)
    assert err.value.field == "followers[4].kind" and err.value.path == ("followers", 4, "kind")
    desc["followers"]["kind"][3] = 0
    desc["followers"]["x0"][5] = "a"
    with pytest.raises(etsmc.ConfigError) as err:
        _etsmc.Spec(desc)
    assert err.value.field == "followers[6].x0"  # entry 5 of the flat column
    desc["followers"]["x0"][5] = 1.0
    desc["graph"]["edges"]["w"] = desc["graph"]["edges"]["w"][:-1]
    with pytest.raises(etsmc.ConfigError, match="equal lengths") as err:
        _etsmc.Spec(desc)
    assert err.value.field == "graph.edges"


def test_misaligned_arrays_are_read_through_the_sequence_path() -> None:
    from etsmc import _etsmc

    s = table_scenario(record="summary")
    desc = s.to_dict()
    x0 = desc["followers"]["x0"]
    raw = np.zeros(x0.nbytes + 1, dtype=np.uint8)
    shifted = raw[1:].view(np.float64)  # 1 byte off an 8-byte boundary
    shifted[:] = x0
    assert shifted.ctypes.data % 8 != 0
    desc["followers"] = {**desc["followers"], "x0": shifted}
    a = _etsmc.simulate(_etsmc.Spec(desc)).summary_columns()
    b = _etsmc.simulate(s._spec).summary_columns()
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in b)


def test_tables_and_edge_columns_pickle_copy_and_own_their_data() -> None:
    import copy
    import pickle

    s = table_scenario(2)
    for back in (pickle.loads(pickle.dumps(s)), copy.deepcopy(s), copy.copy(s)):
        assert back == s
        assert isinstance(back.followers, FollowerTable) and isinstance(back.graph.edges, EdgeColumns)
        assert not back.followers.x0.flags.writeable
    x0 = np.linspace(-5.0, 5.0, 10)
    t = FollowerTable(kinds=KINDS, kind=np.arange(10) % 2, x0=x0)
    x0[0] = 99.0  # the table keeps its own copy
    assert t[0].x0 == (-5.0,)


def test_equality_is_that_of_the_followers() -> None:
    t = FollowerTable(kinds=KINDS, kind=[0, 1, 1], x0=[1.0, 2.0, 3.0])
    swapped = FollowerTable(kinds=KINDS[::-1], kind=[1, 0, 0], x0=[1.0, 2.0, 3.0])
    assert t == swapped and t == tuple(t) and hash(t) == hash(tuple(t))
    assert t != list(t)  # as a tuple, which never equals a list
    assert t != FollowerTable(kinds=KINDS, kind=[0, 1, 0], x0=[1.0, 2.0, 3.0])
    twice = (KINDS[0], KINDS[0])  # one kind listed twice: the numbering does not matter
    assert FollowerTable(kinds=twice, kind=[0, 1], x0=[1.0, 2.0]) == FollowerTable(kinds=twice, kind=[1, 0], x0=[1.0, 2.0])
    e = EdgeColumns([2, 3], [1, 1], [1.0, 0.5])
    assert e == ((2, 1, 1.0), (3, 1, 0.5)) and hash(e) == hash(((2, 1, 1.0), (3, 1, 0.5)))
    assert e != (1, 2) and e != ((2, 1, 1.0), (3, 1, 0.25))
    g = Graph.from_arrays([2], [1], [0.5], pinning=[1.0, 0.0])
    assert g == Graph.from_edges([(2, 1, 0.5)], [1.0, 0.0]) and hash(g) == hash(Graph.from_edges([(2, 1, 0.5)], [1.0, 0.0]))


@pytest.mark.parametrize("pinning", [["a", 1.0], ["1.5", "0"], [True, False], [[1.0, 0.0]], {"b": 1}])
def test_from_arrays_refuses_bad_pinning(pinning) -> None:
    with pytest.raises(etsmc.ConfigError) as err:
        Graph.from_arrays([2], [1], [1.0], pinning=pinning)
    assert err.value.field.startswith("graph.pinning"), err.value.field  # [k]: the entry refused
