"""A long list of followers is read grouped into kinds (the table it stands for): the
same numbers, the same error fields, every override still possible; and what overrides
change is what the typed scenario shows."""

from __future__ import annotations

import dataclasses

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import ConfigError, ExpressionError, Follower, FollowerKind, FollowerTable, Scenario, Trigger, _etsmc, generators
from etsmc.scenario import _GROUP_MIN, _grouped


@pytest.fixture(scope="module")
def swarm() -> Scenario:
    return generators.swarm(2 * _GROUP_MIN, t_end=0.05, dt=1e-3, seed=11)


def test_a_long_list_runs_like_its_table_to_the_last_bit(swarm: Scenario) -> None:
    listed = dataclasses.replace(swarm, followers=tuple(swarm.followers))
    assert _grouped(listed.followers) is not None and isinstance(listed.followers, tuple)
    a = etsmc.simulate(swarm).summary()
    b = etsmc.simulate(listed).summary()
    assert a.equals(b)
    assert _grouped(tuple(swarm.followers)[: _GROUP_MIN - 1]) is None  # a short list is read as a list


def test_errors_in_a_long_list_name_the_follower(swarm: Scenario) -> None:
    followers = list(swarm.followers)
    followers[300] = dataclasses.replace(followers[300], dynamics=("sin(x) + $",))
    with pytest.raises(ExpressionError) as err:
        dataclasses.replace(swarm, followers=followers)
    assert err.value.field == "followers[301].dynamics"
    followers = list(swarm.followers)
    followers[5] = dataclasses.replace(followers[5], x0=(float("nan"),))
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(swarm, followers=followers)
    assert err.value.field == "followers[6].x0"


def test_one_followers_dynamics_can_be_overridden_in_a_long_list(swarm: Scenario) -> None:
    listed = dataclasses.replace(swarm, followers=tuple(swarm.followers))
    changed = listed.with_overrides({"followers[3].dynamics": "-x", "followers[4].x0": 2.0})
    assert changed.followers[2].dynamics == ("-x",) and changed.followers[3].x0 == (2.0,)
    assert changed.followers[5] == listed.followers[5]
    frame = etsmc.sweep(listed, [{"followers[3].dynamics": "-x"}, {"followers[3].dynamics": "-2*x"}])
    assert frame["error"].is_null().all()
    assert frame["events_total"][0] != frame["events_total"][1] or frame["final_error_max"][0] != frame[
        "final_error_max"
    ][1]


def test_a_trigger_override_shows_in_followers_that_follow_the_scenarios_trigger() -> None:
    data = etsmc.presets.sinha2017(dt=1e-2, t_end=0.1).to_dict()
    data["followers"][0]["trigger"] = {"c0": 1e-3}  # no rule: the scenario's, with c0 changed
    s = Scenario.from_dict(data)
    assert s.followers[0].trigger.params["c1"] == 0.2499
    t = s.with_overrides({"trigger.c1": 0.5})
    assert t.followers[0].trigger.params == {**s.followers[0].trigger.params, "c1": 0.5}
    assert t.followers[0].trigger.params["c0"] == 1e-3
    assert t != s and t.to_dict() != s.to_dict()
    # What the typed scenario shows is what runs: its file reads back to the same run.
    back = Scenario.from_dict(t.to_dict())
    assert etsmc.simulate(back).summary().equals(etsmc.simulate(t).summary())


def test_a_sweep_file_run_replaces_the_trigger_with_a_table_that_has_a_rule(tmp_path) -> None:
    path = tmp_path / "runs.toml"
    path.write_text('[[runs]]\ntrigger = { rule = "periodic", h = 0.01 }\n\n[[runs]]\ntrigger.c0 = 0.01\n')
    runs = etsmc.sweeps.load_grid(path)
    assert runs == [{"trigger": {"rule": "periodic", "h": 0.01}}, {"trigger.c0": 0.01}]
    frame = etsmc.sweep(etsmc.presets.sinha2017(dt=1e-3, t_end=0.5), runs)
    assert frame["error"].is_null().all()
    assert frame["trigger.rule"].to_list() == ["periodic", None]
    assert frame["events_total"][0] == 4 * 51  # every h = 10 steps, t = 0 included
    assert frame["trigger.c0"].to_list() == [None, 0.01]


def test_the_list_form_is_what_to_dict_writes(swarm: Scenario) -> None:
    listed = dataclasses.replace(swarm, followers=tuple(swarm.followers))
    d = listed.to_dict()
    assert isinstance(d["followers"], list) and len(d["followers"]) == swarm.n
    assert isinstance(swarm.to_dict()["followers"], dict)  # a table writes its columns
    assert np.array_equal(swarm.to_dict()["followers"]["x0"], np.asarray(swarm.followers.x0).reshape(-1))
    assert Trigger.periodic(1e-2) in {Trigger.periodic(1e-2)}  # hashable: kinds group by it
    assert isinstance(Follower(dynamics="0", x0=1), Follower)


def test_a_pickled_scenario_keeps_followers_that_follow_the_scenarios_trigger() -> None:
    """An executor's worker gets the scenario pickled: its followers whose own trigger has
    no rule must still follow a trigger override there, as in this process."""
    import pickle

    data = etsmc.presets.sinha2017(dt=1e-2, t_end=0.1).to_dict()
    data["followers"][0]["trigger"] = {"c0": 1e-3}
    s = Scenario.from_dict(data)
    back = pickle.loads(pickle.dumps(s))
    assert back == s
    a = s.with_overrides({"trigger.c1": 0.5})
    b = back.with_overrides({"trigger.c1": 0.5})
    assert a.followers[0].trigger == b.followers[0].trigger
    assert a.followers[0].trigger.params["c1"] == 0.5
    import concurrent.futures

    with concurrent.futures.ProcessPoolExecutor(1) as pool:
        there = etsmc.sweep(s, [{"trigger.c1": 0.5}], executor=pool)
    here = etsmc.sweep(s, [{"trigger.c1": 0.5}])
    assert there.equals(here)


def _hand_made(n: int) -> tuple[Follower, ...]:
    """Followers written one by one, as a user writes them: every follower's fields are
    tuples of its own (equal, not the same objects), a trigger made for each follower of
    the third kind, x0 and offsets of their own."""
    dynamics = [["x[1]", "-x[0]"], ["x[1]", "-sin(x[0])"], ["0.1*x[1]", "-x[0]"]]
    out = []
    for i in range(n):
        q = i % 3 if i % 7 else 1
        out.append(
            Follower(
                dynamics=list(dynamics[q]),
                x0=[1.0 + i / n, -0.5 + (i % 5) / 10],
                offset=[0.1 * (i % 4), 0.0],
                disturbance="0.01*sin(t)" if q == 1 else "0",
                trigger=Trigger.periodic(2e-3, signal="sigma") if q == 2 else None,
            )
        )
    return tuple(out)


def _reference_table(followers: tuple[Follower, ...]) -> FollowerTable:
    """The table the followers stand for, grouped here by a dict of their fields."""
    kinds: dict[tuple[object, ...], int] = {}
    for f in followers:
        kinds.setdefault((f.dynamics, f.disturbance, f.trigger), len(kinds))
    return FollowerTable(
        kinds=[FollowerKind(dynamics=d, disturbance=s, trigger=t) for d, s, t in kinds],
        kind=[kinds[(f.dynamics, f.disturbance, f.trigger)] for f in followers],
        x0=[f.x0 for f in followers],
        offset=[f.offset for f in followers],
    )


def _columns(frame: pl.DataFrame) -> dict[str, object]:
    """Each column's bytes (numbers), or its values (names such as an event's reason)."""
    return {s.name: s.to_numpy().tobytes() if s.dtype.is_numeric() else s.to_list() for s in frame.iter_columns()}


def test_a_hand_made_list_runs_like_its_table_to_the_byte() -> None:
    """Equal fields of different objects share a kind, and the run (trajectory, event
    log and summary) is the table's, byte for byte."""
    followers = _hand_made(2 * _GROUP_MIN + 5)
    table = _reference_table(followers)
    assert len(table.kinds) == 3
    grouped = _grouped(followers)
    assert grouped is not None
    assert grouped["kinds"] == [k.to_dict() for k in table.kinds]
    assert np.array_equal(grouped["kind"], table.kind)
    assert grouped["x0"].tobytes() == table.x0.tobytes()
    assert grouped["offset"].tobytes() == table.offset.tobytes()
    base = dict(
        leader=etsmc.Leader(dynamics=["x[1]", "-x[0]"], x0=[1.0, 0.0]),
        graph=generators.random_reachable_graph(len(followers), seed=3),
        controller=etsmc.Controller(law="local", K=2.0, tau=0.5),
        trigger=Trigger.static(0.05, signal="sigma"),
        t_end=0.05,
        dt=1e-3,
    )
    listed = etsmc.simulate(Scenario(followers=followers, **base))
    tabled = etsmc.simulate(Scenario(followers=table, **base))
    for a, b in [
        (listed.trajectory, tabled.trajectory),
        (listed.events, tabled.events),
        (listed.summary(), tabled.summary()),
    ]:
        assert a.height > 0 and _columns(a) == _columns(b)


def test_the_grouping_leaves_to_the_reader_what_a_table_cannot_hold() -> None:
    followers = _hand_made(_GROUP_MIN)
    names = ("dynamics", "disturbance", "trigger", "x0", "offset")
    rows = [tuple(getattr(f, name) for name in names) for f in followers]
    assert rows == [f._row for f in followers]  # the row a follower carries is its fields
    kinds, (kind, x0, offset) = _etsmc.group_followers(rows)
    assert [k[0] for k in kinds] == [followers[i].dynamics for i in (0, 2, 3)]  # first seen first
    assert kind.dtype == np.uint32 and x0.shape == offset.shape == (2 * len(followers),)
    for column, bad in [(3, (1,)), (3, (True, 0.0)), (3, (1.0,)), (4, [0.0, 0.0]), (4, "0")]:
        changed = [list(r) for r in rows]
        changed[7][column] = bad  # an int, a bool, a length other than m, not a tuple
        assert _etsmc.group_followers([tuple(r) for r in changed]) is None
    assert _etsmc.group_followers([*rows[:5], list(rows[5]), *rows[6:]]) is None  # a row not a tuple
    assert _etsmc.group_followers([*rows[:5], rows[5][:4], *rows[6:]]) is None  # nor of five
    assert _etsmc.group_followers([]) is None
    changed = [list(r) for r in rows]
    changed[9][2] = {"h": 1e-3}  # a trigger table: not hashable
    assert _etsmc.group_followers([tuple(r) for r in changed]) is None
    follower = dataclasses.replace(followers[9], trigger={"h": 1e-3})  # read as a list then
    s = Scenario(followers=(*followers[:9], follower, *followers[10:]), **_small(len(followers)))
    assert _grouped(s.followers) is None
    assert Scenario.from_dict(s.to_dict()).followers[9].trigger.params == {"h": 1e-3}


def _small(n: int) -> dict[str, object]:
    return dict(
        leader=etsmc.Leader(dynamics=["x[1]", "-x[0]"], x0=[1.0, 0.0]),
        graph=generators.random_reachable_graph(n, seed=3),
        controller=etsmc.Controller(law="local", K=2.0, tau=0.5),
        trigger=Trigger.periodic(1e-3, signal="sigma"),
        t_end=0.01,
        dt=1e-3,
    )
