"""A long list of follower dicts (``Scenario.from_dict``, a file's ``[[followers]]``) is
read grouped into kinds, as a list of Follower objects is: the same scenario and run as
the same followers given as objects or as a table, the list's errors, the list's names in
overrides; the scenario keeps a copy of what it read, not the caller's dict; and a long
tuple of Follower objects stays a tuple after overrides."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import etsmc
from etsmc import ConfigError, ExpressionError, Follower, FollowerTable, Scenario, Trigger, _toml, generators
from etsmc._etsmc import AS_LIST, DEFAULTS
from etsmc.scenario import _GROUP_MIN
from test_grouping import _columns, _reference_table  # a frame's bytes; the followers' table, grouped by a dict

N = _GROUP_MIN + 44
DYNAMICS = [["x[1]", "-x[0]"], ["x[1]", "-sin(x[0])"], ["0.1*x[1]", "-x[0]"]]
PERIODIC = {"rule": "periodic", "h": 2e-3, "signal": "sigma"}
OWN = {"c0": 0.02}  # no rule: the scenario's trigger with c0 changed


def _kind(i: int) -> int:
    return i % 3 if i % 7 else 1


def _dicts(n: int = N) -> list[dict[str, Any]]:
    """Followers as a user writes them in a dict: every follower's lists its own, a
    disturbance only for kind 1, a trigger table (with its rule, or without) made anew
    for each follower of kind 2 (with rule) and for every 10th (without), x0 given as
    integers for some, offsets for some and as a number for some."""
    out = []
    for i in range(n):
        q = _kind(i)
        f: dict[str, Any] = {"dynamics": list(DYNAMICS[q]), "x0": [1.0 + i / n, -0.5 + (i % 5) / 10]}
        if i % 11 == 0:
            f["x0"] = [i % 3, 1]
        if q == 1:
            f["disturbance"] = "0.01*sin(t)"
        if i % 4 == 1:
            f["offset"] = [0.1 * (i % 3), 0.0]
        elif i % 4 == 2:
            f["offset"] = 0.25
        if q == 2:
            f["trigger"] = dict(PERIODIC)
        elif i % 10 == 3:
            f["trigger"] = dict(OWN)
        out.append(f)
    return out


def _trigger(table: dict[str, Any] | None) -> Trigger | None:
    if table is None:
        return None
    if table == OWN:
        return Trigger.static(0.02, signal="sigma", own=("c0",))
    return Trigger.periodic(2e-3, signal="sigma")


def _objects(dicts: list[dict[str, Any]]) -> tuple[Follower, ...]:
    """The same followers as Follower objects, written out by hand."""
    return tuple(
        Follower(
            dynamics=f["dynamics"],
            x0=f["x0"],
            offset=f.get("offset", 0.0),
            disturbance=f.get("disturbance", "0"),
            trigger=_trigger(f.get("trigger")),
        )
        for f in dicts
    )


def _base(n: int = N) -> dict[str, Any]:
    return dict(
        leader=etsmc.Leader(dynamics=["x[1]", "-x[0]"], x0=[1.0, 0.0]),
        graph=generators.random_reachable_graph(n, seed=3),
        controller=etsmc.Controller(law="local", K=2.0, tau=0.5),
        trigger=Trigger.static(0.05, signal="sigma"),
        t_end=0.02,
        dt=1e-3,
    )


def _data(followers: Any, n: int = N) -> dict[str, Any]:
    """A scenario dict of these followers (a list of dicts) and the base's other tables."""
    data = Scenario(followers=_reference_table(_objects(_dicts(n))), **_base(n)).to_dict()
    edges = data["graph"]["edges"]
    data["graph"] = {  # as lists, as a file holds them
        "edges": [[i, j, w] for i, j, w in zip(*(edges[k].tolist() for k in "ijw"), strict=True)],
        "pinning": data["graph"]["pinning"].tolist(),
    }
    data["followers"] = followers
    return data


def test_a_long_dict_list_is_the_scenario_of_its_objects_and_of_its_table() -> None:
    dicts = _dicts()
    objects = _objects(dicts)
    table = _reference_table(objects)
    assert len(table.kinds) == 5  # kinds 0, 1, 2 and the own trigger in kinds 0 and 1
    from_dict = Scenario.from_dict(_data(dicts))
    from_objects = Scenario(followers=objects, **_base())
    from_table = Scenario(followers=table, **_base())
    assert isinstance(from_dict.followers, FollowerTable)  # grouped: no object per follower
    assert len(from_dict.followers.kinds) == len(table.kinds)
    assert from_dict == from_objects == from_table
    assert from_dict.followers == objects and tuple(from_dict.followers) == objects
    # The list reader's scenario (Spec.read reads the list as it is, follower by
    # follower): the independent reference of what the grouped table stands for.
    data = _data(dicts)
    spec, c = etsmc._etsmc.Spec.read(data)
    from_list = Scenario._from_spec(spec, c, (data, []))
    assert isinstance(from_list.followers, tuple)
    assert from_dict == from_list
    runs = [etsmc.simulate(s) for s in (from_list, from_dict, from_objects, from_table)]
    for frames in zip(*[(r.trajectory, r.events, r.summary()) for r in runs], strict=True):
        assert frames[0].height > 0
        assert _columns(frames[0]) == _columns(frames[1]) == _columns(frames[2]) == _columns(frames[3])


def test_followers_of_new_strings_beyond_the_remembered_identities_group_by_value() -> None:
    # 3000 followers whose dynamics strings are all new objects (as a parsed file's are):
    # past the identities Rust remembers, they are compared by value, still 3 kinds.
    n = 3000
    dicts = [{"dynamics": ["".join(["x[", "1]"]), "".join(["-", "x[0]"]) if i % 3 else "-sin(x[0])"],
              "x0": [1.0 + i / n, 0.0]} for i in range(n)]
    assert dicts[0]["dynamics"][0] is not dicts[3]["dynamics"][0]
    s = Scenario.from_dict(_data(dicts, n))
    assert isinstance(s.followers, FollowerTable) and len(s.followers.kinds) == 2
    assert s == Scenario(followers=tuple(Follower(**d) for d in dicts), **_base(n))


def test_missing_keys_take_the_readers_defaults() -> None:
    dicts = [{"dynamics": ["x[1]", "-x[0]"], "x0": [float(i), 0.0]} for i in range(N)]
    dicts[7]["disturbance"] = None  # None is the default too
    s = Scenario.from_dict(_data(dicts))
    assert isinstance(s.followers, FollowerTable) and len(s.followers.kinds) == 1
    f = s.followers[7]
    assert f.offset == (DEFAULTS["followers.offset"],) * 2
    assert f.disturbance == (DEFAULTS["agent.disturbance"],) * 2
    assert f.trigger is None and f.x0 == (7.0, 0.0)
    assert s.followers == tuple(Follower(dynamics=d["dynamics"], x0=d["x0"]) for d in dicts)


def test_followers_with_their_own_trigger_tables_are_grouped() -> None:
    dicts = _dicts()
    s = Scenario.from_dict(_data(dicts))
    own = [k for k in s.followers.kinds if k.trigger is not None and k.trigger.own is not None]
    assert len(own) == 2 and all(k.trigger.params["c0"] == 0.02 for k in own)
    # They follow the scenario's trigger: an override of it changes them, as in the list.
    t = s.with_overrides({"trigger.min_interval": 1e-3})
    assert t.followers[3].trigger.min_interval == 1e-3 and t.followers[3].trigger.params["c0"] == 0.02
    assert t.followers[2].trigger.min_interval == 0.0  # a trigger with its rule is its own
    assert t == Scenario(followers=_objects(dicts), **_base()).with_overrides({"trigger.min_interval": 1e-3})


def _error(load: Any) -> ConfigError:
    with pytest.raises(ConfigError) as err:
        load()
    return err.value


def _same_error(a: ConfigError, b: ConfigError) -> None:
    assert (type(a), a.field, a.path, str(a)) == (type(b), b.field, b.path, str(b))


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("kind", 0),  # an unknown key
        ("x0", [1.0, 2.0, 3.0]),  # another length
        ("x0", ["1.0", 0.0]),  # not a number
        ("x0", True),  # a bool is not a number
        ("x0", []),
        ("offset", [0.1]),
        ("dynamics", ["x[1]", "-x[0] + $"]),  # grouped, and refused by the reader
        ("dynamics", "x"),  # one expression for m = 2
        ("x0", [float("nan"), 0.0]),
        ("trigger", {"rule": "periodic"}),  # no h
        ("trigger", {"rule": "periodic", "h": 1e-3, "c0": 1.0}),
        ("disturbance", ["0"]),
    ],
)
def test_a_long_list_that_a_table_cannot_hold_gives_the_lists_error(key: str, value: Any) -> None:
    short, long = _dicts(8), _dicts()
    for dicts in (short, long):
        dicts[6][key] = copy.deepcopy(value)  # follower 7
    a = _error(lambda: Scenario.from_dict(_data(short, 8)))
    b = _error(lambda: Scenario.from_dict(_data(long)))
    _same_error(a, b)
    assert b.field.startswith("followers[7]"), b.field
    if key == "dynamics" and isinstance(value, list):
        assert isinstance(b, ExpressionError) and b.column == a.column


def test_an_error_in_the_last_follower_names_it() -> None:
    dicts = _dicts()
    dicts[-1]["dynamics"] = ["x[1]", "sin("]
    err = _error(lambda: Scenario.from_dict(_data(dicts)))
    assert isinstance(err, ExpressionError) and err.field == f"followers[{N}].dynamics[1]"
    assert err.path == ("followers", N, "dynamics", 1)


def test_the_callers_dict_stays_theirs() -> None:
    data = _data(_dicts())
    before = copy.deepcopy(data)
    s = Scenario.from_dict(data)
    assert data == before  # not changed (a grouped table is the scenario's own)
    expected = s.with_overrides({"controller.K": 3.0})
    data["followers"][4]["x0"] = [9.0, 9.0]
    data["followers"].append(dict(data["followers"][0]))
    data["controller"]["K"] = 7.0
    data["trigger"]["c0"] = 1.0
    assert s.followers[4].x0 != (9.0, 9.0) and s.controller.K == 2.0
    after = s.with_overrides({"controller.K": 3.0})
    assert after == expected and after.n == N and after.trigger.params["c0"] == 0.05
    assert s.check().lambda2 == Scenario.from_dict(before).check().lambda2


def test_the_callers_columns_stay_theirs() -> None:
    s0 = Scenario(followers=_reference_table(_objects(_dicts())), **_base())
    data = s0.to_dict()  # the followers' columns as numpy arrays
    x0 = data["followers"]["x0"] = data["followers"]["x0"].copy()
    s = Scenario.from_dict(data)
    x0[:] = 5.0  # the caller's array, changed in place
    assert s.with_overrides(dt=5e-4).followers == s0.followers
    assert not np.shares_memory(s._source[0]["followers"]["x0"], x0)


def test_overrides_name_the_followers_of_a_long_dict_list_as_the_list() -> None:
    dicts = _dicts()
    s = Scenario.from_dict(_data(dicts))
    objects = Scenario(followers=_objects(dicts), **_base())
    assert s._source[0]["followers"][AS_LIST] is True
    for bad in (
        {f"followers[{N}].x0": "a"},
        {"followers[300].x0": [1.0]},
        {"followers[3].kind": 0},
        {"followers.x0": [0.0] * N},
        {f"followers[{N + 1}].x0": 1.0},
    ):
        err = _error(lambda: s.with_overrides(bad))
        _same_error(err, _error(lambda: objects.with_overrides(bad)))  # noqa: B023
        assert err.field.startswith("followers"), err.field
    assert _error(lambda: s.with_overrides({"followers[300].x0": "a"})).field == "followers[300].x0"
    assert "[[followers]] (follower 3)" in str(_error(lambda: s.with_overrides({"followers[3].kind": 0})))
    t = s.with_overrides({"followers[300].x0": [5.0, 6.0], "followers[2].dynamics": ["0", "0"]})
    assert t.followers[299].x0 == (5.0, 6.0) and t.followers[1].dynamics == ("0", "0")
    assert t.followers[298] == s.followers[298]


def test_a_pickled_scenario_of_a_long_dict_list_is_the_same() -> None:
    s = Scenario.from_dict(_data(_dicts()))
    back = pickle.loads(pickle.dumps(s))
    assert back == s and isinstance(back.followers, FollowerTable)
    err = _error(lambda: back.with_overrides({"followers[300].x0": "a"}))
    _same_error(err, _error(lambda: s.with_overrides({"followers[300].x0": "a"})))
    assert etsmc.simulate(back).summary().equals(etsmc.simulate(s).summary())


def test_a_file_of_many_followers_is_grouped(tmp_path: Path) -> None:
    dicts = _dicts()
    data = _data(dicts)
    path = tmp_path / "many.toml"
    path.write_text(_toml.dumps(data))
    assert path.read_text().count("[[followers]]") == N
    s = Scenario.from_toml(path)
    assert isinstance(s.followers, FollowerTable) and len(s.followers.kinds) == 5
    assert s == Scenario.from_dict(data)
    assert s.followers == _objects(dicts)


def test_a_list_of_nearly_all_different_followers_is_read_as_a_list() -> None:
    dicts = [{"dynamics": ["x[1]", f"-{1 + i / N}*x[0]"], "x0": [1.0, 0.0]} for i in range(N)]
    s = Scenario.from_dict(_data(dicts))
    assert isinstance(s.followers, tuple) and len(s.followers) == N
    objects = tuple(Follower(**d) for d in dicts)
    keyword = Scenario(followers=objects, **_base())
    assert etsmc.scenario._grouped(objects) is None  # the same bound for objects
    assert s == keyword
    # At most one kind per 8 followers: N // 8 kinds are grouped, one more is not.
    for kinds, grouped in [(N // 8, True), (N // 8 + 1, False)]:
        some = [dict(d, dynamics=["x[1]", f"-{1 + i % kinds}*x[0]"]) for i, d in enumerate(dicts)]
        assert isinstance(Scenario.from_dict(_data(some)).followers, FollowerTable) is grouped


def test_a_long_tuple_of_objects_stays_a_tuple_after_overrides() -> None:
    objects = _objects(_dicts())
    s = Scenario(followers=objects, **_base())
    t = s.with_overrides({"followers[3].x0": [5.0, 5.0], "followers[10].dynamics": ["0", "0"]})
    assert type(t.followers) is tuple and len(t.followers) == N
    assert t.followers[2].x0 == (5.0, 5.0) and t.followers[9].dynamics == ("0", "0")
    assert all(t.followers[i] is objects[i] for i in range(N) if i not in (2, 9))
    assert etsmc.simulate(t).summary().equals(etsmc.simulate(Scenario(followers=t.followers, **_base())).summary())
    # A trigger override changes the followers that follow the scenario's trigger only.
    u = s.with_overrides({"trigger.min_interval": 1e-3})
    assert type(u.followers) is tuple and u.followers[3].trigger.min_interval == 1e-3
    assert u.followers[2] is objects[2] and u.followers[0] is objects[0]
    # The followers replaced as a whole are what the new value gives.
    table = _reference_table(objects)
    assert isinstance(s.with_overrides(followers=table).followers, FollowerTable)
    assert type(s.with_overrides(followers=list(objects)).followers) is tuple
