"""Overrides of one follower's dynamics, disturbance or trigger on a long list (read
grouped into kinds) and on a FollowerTable are applied to the table in the core
(docs/scenario.md, "Overrides and sweeps"): the runs equal those of the scenario written
by hand with that follower changed, the typed scenario shows the change, and bad values
are named as the list names them."""

from __future__ import annotations

import concurrent.futures
import dataclasses
from typing import Any

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import ConfigError, ExpressionError, Follower, FollowerKind, FollowerTable, Scenario, Trigger, generators
from etsmc.scenario import _GROUP_MIN, _grouped

N = _GROUP_MIN + 44

_DYNAMICS = ["-x + sin(t)", "0.1*sin(x) + cos(t)", "-0.5*x"]
_OWN = Trigger.periodic(2e-3, signal="sigma")


def _follower(i: int) -> Follower:
    """Follower i + 1: of kind i % 3; kind 1 disturbed, kind 2 with a trigger of its own."""
    q = i % 3
    return Follower(
        dynamics=_DYNAMICS[q],
        x0=1.0 + i / N,
        offset=0.1 * (i % 4),
        disturbance="0.01*sin(t)" if q == 1 else "0",
        trigger=_OWN if q == 2 else None,
    )


def _followers(changed: dict[int, dict[str, Any]] | None = None) -> tuple[Follower, ...]:
    """The followers written one by one, follower k (1..N) with the fields ``changed[k]``."""
    out = [_follower(i) for i in range(N)]
    for k, fields in (changed or {}).items():
        out[k - 1] = dataclasses.replace(out[k - 1], **fields)
    return tuple(out)


def _table() -> FollowerTable:
    kinds = [
        FollowerKind(dynamics=_DYNAMICS[q], disturbance="0.01*sin(t)" if q == 1 else "0", trigger=_OWN if q == 2 else None)
        for q in range(3)
    ]
    return FollowerTable(
        kinds=kinds,
        kind=[i % 3 for i in range(N)],
        x0=[1.0 + i / N for i in range(N)],
        offset=[0.1 * (i % 4) for i in range(N)],
    )


_BASE = dict(
    leader=etsmc.Leader(dynamics="cos(t)", x0=0.0),
    graph=generators.random_reachable_graph(N, seed=3),
    controller=etsmc.Controller(law="local", K=2.0, tau=0.5),
    trigger=Trigger.static(0.05, signal="sigma"),
    t_end=0.05,
    dt=1e-3,
)


def _scenario(followers: Any) -> Scenario:
    return Scenario(followers=followers, **_BASE)


@pytest.fixture(scope="module")
def forms() -> dict[str, Scenario]:
    """The same scenario as a long list (read grouped into kinds) and as a table."""
    listed = _scenario(_followers())
    assert isinstance(listed.followers, tuple) and _grouped(listed.followers) is not None
    tabled = _scenario(_table())
    assert tabled == listed
    return {"list": listed, "table": tabled}


def _read_as_list(s: Scenario) -> Scenario:
    """``s`` read from its dict as a list, follower by follower, without kinds: a long
    list of dicts is grouped into kinds too, but not one whose follower 1 has its x0 as a
    numpy array (a value the grouping leaves to the reader, which reads it as the list)."""
    data = s.to_dict()
    data["followers"][0]["x0"] = np.asarray(data["followers"][0]["x0"])
    listed = Scenario.from_dict(data)
    assert isinstance(listed._source[0]["followers"], list) and type(listed.followers) is tuple
    return listed


def _columns(frame: pl.DataFrame) -> dict[str, object]:
    """Each column's bytes (numbers), or its values (names such as an event's reason)."""
    return {s.name: s.to_numpy().tobytes() if s.dtype.is_numeric() else s.to_list() for s in frame.iter_columns()}


def _same_run(a: Scenario, b: Scenario) -> None:
    ra, rb = etsmc.simulate(a), etsmc.simulate(b)
    for fa, fb in [(ra.trajectory, rb.trajectory), (ra.events, rb.events), (ra.summary(), rb.summary())]:
        assert fa.height > 0 and _columns(fa) == _columns(fb)


# (override, the follower's fields it stands for, written by hand)
_CASES = [
    ({"followers[3].dynamics": "-2*x + cos(t)"}, {3: {"dynamics": "-2*x + cos(t)"}}),
    ({"followers[3].disturbance": "0.2*cos(t)"}, {3: {"disturbance": "0.2*cos(t)"}}),
    # A table replaces the whole trigger (the scenario's, or the follower's own).
    ({"followers[4].trigger": {"rule": "periodic", "h": 4e-3, "signal": "sigma"}}, {4: {"trigger": Trigger.periodic(4e-3, signal="sigma")}}),
    ({"followers[3].trigger": Trigger.static(0.02, signal="sigma")}, {3: {"trigger": Trigger.static(0.02, signal="sigma")}}),
    # A parameter: of the scenario's trigger (follower 4 has none of its own: it gets a
    # trigger without rule, which sets c0 and follows the scenario's for the rest) or its own.
    ({"followers[4].trigger.c0": 0.01}, {4: {"trigger": Trigger.static(0.01, signal="sigma", own=("c0",))}}),
    ({"followers[3].trigger.h": 5e-3}, {3: {"trigger": Trigger.periodic(5e-3, signal="sigma")}}),
    # Two overrides of one follower.
    (
        {"followers[3].dynamics": "-2*x", "followers[3].trigger.h": 5e-3, "followers[3].x0": 0.25},
        {3: {"dynamics": "-2*x", "trigger": Trigger.periodic(5e-3, signal="sigma"), "x0": 0.25}},
    ),
]


@pytest.mark.parametrize("form", ["list", "table"])
@pytest.mark.parametrize(("overrides", "changed"), _CASES)
def test_an_override_of_one_follower_runs_as_written_by_hand(
    forms: dict[str, Scenario], form: str, overrides: dict[str, Any], changed: dict[int, dict[str, Any]]
) -> None:
    got = forms[form].with_overrides(overrides)
    by_hand = _scenario(_followers(changed))
    _same_run(got, by_hand)
    # The list reader, without kinds: the same run.
    _same_run(got, _read_as_list(by_hand))
    # The typed scenario shows the change; the table got one kind for the follower, the
    # list stays the tuple it was, with the follower replaced.
    assert got.followers == by_hand.followers and got == by_hand
    for k in changed:
        assert got.followers[k - 1] == by_hand.followers[k - 1] != forms[form].followers[k - 1]
    if form == "table":
        assert isinstance(got.followers, FollowerTable) and len(got.followers.kinds) == 4
        assert got.followers.kinds[:3] == _table().kinds
    else:
        assert type(got.followers) is tuple
        kept = [i for i in range(N) if i + 1 not in changed]
        assert all(got.followers[i] is forms[form].followers[i] for i in kept)


@pytest.mark.parametrize("form", ["list", "table"])
def test_overrides_one_after_the_other_share_the_followers_own_kind(forms: dict[str, Scenario], form: str) -> None:
    s = forms[form].with_overrides({"followers[3].dynamics": "-2*x"})
    s = s.with_overrides({"followers[3].trigger.h": 5e-3}).with_overrides({"followers[3].x0": 0.25})
    by_hand = _scenario(_followers({3: {"dynamics": "-2*x", "trigger": Trigger.periodic(5e-3, signal="sigma"), "x0": 0.25}}))
    if form == "table":
        assert len(s.followers.kinds) == 4
    else:
        assert type(s.followers) is tuple and s.followers[2] == by_hand.followers[2]
    _same_run(s, by_hand)


def test_a_whole_follower_replaced(forms: dict[str, Scenario]) -> None:
    new = Follower(dynamics="-x", x0=3.0, trigger=Trigger.periodic(3e-3, signal="sigma"))
    listed = _followers()
    by_hand = _scenario((*listed[:4], new, *listed[5:]))
    for s in forms.values():
        got = s.with_overrides({"followers[5]": new})
        assert got.followers[4] == new
        _same_run(got, by_hand)


@pytest.mark.parametrize("form", ["list", "table"])
def test_a_follower_out_of_range(forms: dict[str, Scenario], form: str) -> None:
    for key in ["followers[301].dynamics", "followers[301].trigger.c0", "followers[0].disturbance", "followers[301].x0"]:
        with pytest.raises(ConfigError) as err:
            forms[form].with_overrides({key: "0"})
        n = key.split("[")[1].split("]")[0]
        assert err.value.field == f"followers[{n}]"  # as a list of any length names it
        assert f"no follower {n} (followers are 1..{N})" in str(err.value)


_BAD = [
    ({"followers[3].dynamics": "sin(x) + sine(t)"}, ExpressionError, "followers[3].dynamics"),
    ({"followers[3].dynamics": 5}, ConfigError, "followers[3].dynamics"),
    ({"followers[3].disturbance": "x"}, ConfigError, "followers[3].disturbance"),
    ({"followers[4].trigger.c0": -1.0}, ConfigError, "followers[4].trigger.c0"),
    ({"followers[4].trigger.c0": "big"}, ConfigError, "followers[4].trigger.c0"),
    ({"followers[4].trigger.foo": 1.0}, ConfigError, "followers[4].trigger.foo"),
    ({"followers[4].trigger": {"rule": "periodic", "signal": "sigma"}}, ConfigError, "followers[4].trigger.h"),
    ({"followers[3].trigger.rule": "often"}, ConfigError, "followers[3].trigger.rule"),
    ({"followers[3].trigger.h": 5e-3, "followers[3].dynamics": "x +"}, ExpressionError, "followers[3].dynamics"),
]


@pytest.mark.parametrize(("overrides", "cls", "field"), _BAD)
def test_an_invalid_value_is_named_as_the_list_names_it(
    forms: dict[str, Scenario], overrides: dict[str, Any], cls: type[Exception], field: str
) -> None:
    listed = _read_as_list(forms["list"])
    with pytest.raises(cls) as want:
        listed.with_overrides(overrides)
    assert want.value.field == field
    for form in ["list", "table"]:
        with pytest.raises(cls) as got:
            forms[form].with_overrides(overrides)
        assert type(got.value) is type(want.value)
        assert got.value.field == field and got.value.path == want.value.path
        assert "kind" not in str(got.value)
        if cls is ExpressionError:
            assert got.value.column == want.value.column


def test_a_key_no_follower_has(forms: dict[str, Scenario]) -> None:
    with pytest.raises(ConfigError) as err:
        forms["list"].with_overrides({"followers[3].dynamic": "-x"})
    assert err.value.field == "followers[3].dynamic"
    assert "'dynamics'" in str(err.value)


@pytest.mark.parametrize("form", ["list", "table"])
def test_a_sweep_over_one_followers_dynamics(forms: dict[str, Scenario], form: str) -> None:
    values = ["-x", "-2*x + sin(t)", "0.5*cos(x)", "sin(x) + sine(t)"]
    frame = etsmc.sweep(forms[form], {"followers[2].dynamics": values})
    for k, (row, v) in enumerate(zip(frame.iter_rows(named=True), values[:3], strict=False)):
        want = etsmc.sweep(_scenario(_followers({2: {"dynamics": v}})), [{}]).row(0, named=True)
        assert row.pop("followers[2].dynamics") == v
        assert (row.pop("run"), want.pop("run")) == (k, 0)
        assert row == want
        assert row["error"] is None
    assert "followers[2].dynamics" in frame["error"][3] and "kind" not in frame["error"][3]
    # Chunks on an executor read the same source.
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        chunked = etsmc.sweep(forms[form], {"followers[2].dynamics": values}, executor=pool, chunk_size=1)
    assert chunked.equals(frame)
    assert np.isfinite(frame["final_error_max"][:3].to_numpy()).all()


# Overrides a list refuses or accepts whatever its length (the reviewer's cases).
_AS_LIST = [
    {"followers[3].kind": 0},
    {"followers[3].dynamic": "-x"},
    {"followers[3].x0": [1.0, 2.0]},
    {"followers[3].offset": [1.0, 2.0]},
    {"followers[3].x0": "a"},
    {"followers[3].x0[0]": 2.0},
    {"followers[3].x0[1]": 2.0},
    {"leader.x0[0]": 0.5},
    {"followers[3]": {"x0": 1.0}},
    {"followers[3]": {"x0": 1.0, "dynamics": "-x", "kind": 0}},
    {"followers[3]": 1.0},
    {"followers[3][0]": 1.0},
    {"followers[301]": {"x0": 1.0, "dynamics": "-x"}},
    {"followers[301].dynamics": "-x"},
    {"followers.kinds": []},
    {"followers.kind": [0] * N},
]


@pytest.mark.parametrize("overrides", _AS_LIST)
def test_a_long_list_is_overridden_as_a_list_read_as_one(forms: dict[str, Scenario], overrides: dict[str, Any]) -> None:
    listed = _read_as_list(forms["list"])
    try:
        want = listed.with_overrides(overrides)
    except ConfigError as err:
        with pytest.raises(ConfigError) as got:
            forms["list"].with_overrides(overrides)
        assert (got.value.field, str(got.value)) == (err.field, str(err))
    else:
        got = forms["list"].with_overrides(overrides)
        assert got == want
        _same_run(got, want)


def test_a_table_and_a_list_say_the_same_of_a_followers_state_of_the_wrong_length(forms: dict[str, Scenario]) -> None:
    want = "followers[3].x0: has 2 components but the leader's x0 has 1 (m = 1)"
    for form in ["list", "table"]:
        with pytest.raises(ConfigError) as err:
            forms[form].with_overrides({"followers[3].x0": [1.0, 2.0]})
        assert str(err.value) == want
