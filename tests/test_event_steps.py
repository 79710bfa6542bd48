"""The event log's integer grid columns (``step``, ``iet_steps``) and windowed event rates."""

from __future__ import annotations

import collections

import polars as pl
import pytest

import etsmc
from etsmc import ConfigError, Trigger, presets
from etsmc.analysis import event_rate


@pytest.fixture(scope="module")
def paper() -> etsmc.Result:
    return etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=1.0), record="events")


def test_step_is_the_grid_index_of_t(paper: etsmc.Result) -> None:
    ev = paper.events
    assert ev is not None
    assert ev["step"].dtype == pl.Int32 and ev["iet_steps"].dtype == pl.Int32
    steps = ev["step"].to_list()
    # t_k = k dt, computed the same way: bit-equal, not approximately.
    assert [s * paper.dt for s in steps] == ev["t"].to_list()
    assert ev.filter(pl.col("k") == 0)["step"].to_list() == [0, 0, 0, 0]
    assert max(steps) <= paper.steps


def test_iet_steps_is_the_distance_to_the_previous_event(paper: etsmc.Result) -> None:
    ev = paper.events
    assert ev is not None
    last: dict[int, int] = {}
    expected = []
    for agent, step in ev.select("agent", "step").iter_rows():
        expected.append(None if agent not in last else step - last[agent])
        last[agent] = step
    assert ev["iet_steps"].to_list() == expected
    assert (ev["iet_steps"].is_null() == (ev["k"] == 0)).all()
    # One step apart is one integer; the float iet of the same events is not one value.
    one = ev.filter(pl.col("iet_steps") == 1)
    assert one.height > 100
    assert one["iet"].n_unique() > 1
    assert one["iet"].to_numpy() == pytest.approx(paper.dt, rel=1e-9)


def test_polars_group_by_dynamic_takes_the_step_column(paper: etsmc.Result) -> None:
    ev = paper.events
    assert ev is not None
    with pytest.raises(Exception):  # noqa: B017 - what the step column is for
        ev.group_by_dynamic("t", every="100i", group_by="agent").agg(pl.len())
    counts = ev.group_by_dynamic("step", every="100i", group_by="agent").agg(pl.len())
    assert counts["len"].sum() == ev.height


def test_event_rate_against_a_hand_count(paper: etsmc.Result) -> None:
    ev = paper.events
    assert ev is not None
    w = 64
    rate = event_rate(ev, w, dt=paper.dt, steps=paper.steps)
    hand: collections.Counter[tuple[int, int]] = collections.Counter()
    for agent, step in ev.select("agent", "step").iter_rows():
        hand[(agent, step // w * w)] += 1
    windows = range(0, paper.steps + 1, w)  # 0, 64, ..., 960: 16 windows
    assert len(windows) == 16
    assert rate.select("agent", "step").rows() == [(a, s) for a in (1, 2, 3, 4) for s in windows]
    assert rate["events"].to_list() == [hand[(a, s)] for a in (1, 2, 3, 4) for s in windows]
    assert rate["t"].to_list() == [s * paper.dt for a in (1, 2, 3, 4) for s in windows]
    assert rate["rate"].to_list() == pytest.approx([hand[(a, s)] / (w * 1e-3) for a in (1, 2, 3, 4) for s in windows])


def test_event_rate_of_a_periodic_trigger_and_empty_windows() -> None:
    # periodic(h = 0.01), dt = 1e-3, T = 1: events at steps 0, 10, ..., 1000.
    s = presets.sinha2017(dt=1e-3, t_end=1.0).with_overrides(trigger=Trigger.periodic(0.01))
    result = etsmc.simulate(s, record="events")
    assert result.events is not None
    rate = event_rate(result.events, 50, dt=1e-3)
    one = rate.filter(pl.col("agent") == 1)
    assert one["step"].to_list() == list(range(0, 1001, 50))
    assert one["events"].to_list() == [5] * 20 + [1]  # 5 per 50 steps; step 1000 alone
    assert one["rate"].to_list() == pytest.approx([100.0] * 20 + [20.0])
    # Without the initial samples, and windows beyond the last event up to `steps`.
    later = event_rate(result.events.filter(pl.col("k") > 0), 300, dt=1e-3, steps=1200)
    assert later.filter(pl.col("agent") == 2)["events"].to_list() == [29, 30, 30, 11, 0]


def test_event_rate_refuses_bad_input(paper: etsmc.Result) -> None:
    with pytest.raises(ConfigError, match="window_steps"):
        event_rate(paper.events, 0, dt=paper.dt)
    with pytest.raises(ConfigError, match="window_steps"):
        event_rate(paper.events, 2.5, dt=paper.dt)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="'step'"):
        event_rate(pl.DataFrame({"agent": [1], "t": [0.0]}), 10, dt=1e-3)
