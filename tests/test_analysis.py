"""Event statistics and the Zeno / step-bound diagnosis."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import etsmc
from etsmc import Trigger, analysis, presets

DT, T_END = 1e-3, 2.0


@pytest.fixture(scope="module")
def paper() -> etsmc.Result:
    return etsmc.simulate(presets.sinha2017(dt=DT, t_end=T_END))


def by_agent(events: pl.DataFrame) -> dict[int, np.ndarray]:
    """Event times per follower, computed with numpy only."""
    agents = events["agent"].to_numpy()
    t = events["t"].to_numpy()
    return {int(a): np.sort(t[agents == a]) for a in np.unique(agents)}


def test_zeno_diagnosis_on_the_paper_preset() -> None:
    zeno = analysis.zeno_diagnosis(presets.sinha2017(dt=DT, t_end=T_END))
    assert zeno["agent"].to_list() == [1, 2, 3, 4]
    assert zeno["step_bound"].to_list() == [True] * 4
    np.testing.assert_allclose(zeno["iet_min"].to_numpy(), DT, rtol=1e-9)
    np.testing.assert_allclose(zeno["iet_min_half"].to_numpy(), DT / 2, rtol=1e-9)
    np.testing.assert_allclose(zeno["ratio"].to_numpy(), 2.0, rtol=1e-9)
    np.testing.assert_allclose(zeno["iet_min_steps"].to_numpy(), 1.0, rtol=1e-9)
    assert ((zeno["events_per_step"] > 0) & (zeno["events_per_step"] <= 1)).all()


def test_zeno_diagnosis_of_a_trigger_with_its_own_minimum() -> None:
    s = presets.sinha2017(dt=DT, t_end=1.0).with_overrides(trigger=Trigger.periodic(0.02))
    zeno = analysis.zeno_diagnosis(s)
    assert not zeno["step_bound"].any()
    np.testing.assert_allclose(zeno["ratio"].to_numpy(), 1.0, rtol=1e-9)
    np.testing.assert_allclose(zeno["events_per_step"].to_numpy(), 50 / 1000)


def test_inter_event_stats_against_numpy(paper: etsmc.Result) -> None:
    stats = analysis.inter_event_stats(paper.events)
    times = by_agent(paper.events)
    assert stats["agent"].to_list() == sorted(times)
    for row in stats.iter_rows(named=True):
        iet = np.diff(times[row["agent"]])
        assert row["events"] == len(iet) + 1
        assert row["iet_min"] == pytest.approx(iet.min(), rel=1e-12)
        assert row["iet_median"] == pytest.approx(np.median(iet), rel=1e-12)
        assert row["iet_mean"] == pytest.approx(iet.mean(), rel=1e-9)
        assert row["iet_max"] == pytest.approx(iet.max(), rel=1e-12)


def test_savings_and_events_per_step_against_counts(paper: etsmc.Result) -> None:
    steps = paper.steps
    assert steps == round(T_END / DT)
    counts = {a: len(t) for a, t in by_agent(paper.events).items()}
    savings = dict(analysis.savings_vs_periodic(paper.events, steps).rows())
    per_step = dict(analysis.events_per_step(paper.events, steps).rows())
    for a, n in counts.items():
        assert savings[a] == pytest.approx(1 - n / (steps + 1))
        assert per_step[a] == pytest.approx((n - 1) / steps)
    summary = paper.summary()
    np.testing.assert_allclose(summary["events_per_step"].to_numpy(), [per_step[a] for a in sorted(per_step)])
    assert summary["events"].to_list() == [counts[a] for a in sorted(counts)]


def test_settling_time_agrees_with_the_summary(paper: etsmc.Result) -> None:
    tol = paper.scenario.settle_tol
    ours = analysis.settling_time(paper.trajectory, tol)
    theirs = paper.summary().select("agent", "settling_time")
    assert ours["agent"].to_list() == theirs["agent"].to_list()
    for a, b in zip(ours["settling_time"].to_list(), theirs["settling_time"].to_list(), strict=True):
        assert (a is None and b is None) or a == pytest.approx(b)
    # and by hand, from the definition
    traj = paper.trajectory.filter(pl.col("agent") == 2).sort("t")
    err, t = np.abs(traj["e"].to_numpy()), traj["t"].to_numpy()
    bad = np.nonzero(err > tol)[0]
    expected = t[bad[-1] + 1] if bad.size and bad[-1] + 1 < t.size else (None if bad.size else t[0])
    assert ours.filter(pl.col("agent") == 2)["settling_time"].item() == pytest.approx(expected)


def test_settling_time_for_m_greater_than_one() -> None:
    traj = pl.DataFrame(
        {
            "t": [0.0, 0.0, 1.0, 1.0, 2.0, 2.0],
            "agent": [0, 1, 0, 1, 0, 1],
            "e_0": [None, 1.0, None, 0.006, None, 0.001],
            "e_1": [None, 1.0, None, 0.009, None, 0.001],
        }
    )
    assert analysis.settling_time(traj, 0.01)["settling_time"].to_list() == [2.0]  # |(0.006, 0.009)| = 0.0108
    assert analysis.settling_time(traj, 0.011)["settling_time"].to_list() == [1.0]


@settings(max_examples=20, deadline=None)
@given(
    c0=st.floats(1e-3, 0.5),
    dwell=st.floats(0.0, 0.05),
    heartbeat=st.floats(0.05, 0.5),
    signal=st.sampled_from(["tracking", "sigma"]),
)
def test_event_invariants(c0: float, dwell: float, heartbeat: float, signal: str) -> None:
    """Dwell time and heartbeat bound every inter-event time; at most one event per step."""
    s = presets.sinha2017("matched", dt=DT, t_end=1.0).with_overrides(
        trigger=Trigger.static(c0, signal=signal, min_interval=dwell, max_interval=heartbeat)
    )
    result = etsmc.simulate(s, record="events")
    ev = result.events
    iet = ev["iet"].drop_nulls().to_numpy()
    assert np.all(iet >= dwell - 1e-9 * max(dwell, DT))
    assert np.all(iet <= heartbeat + DT + 1e-9)  # the heartbeat is checked on the grid
    counts = ev.group_by("agent").len()["len"].to_numpy()
    assert np.all(counts <= result.steps + 1)
    assert (ev.filter(pl.col("k") == 0)["reason"] == "init").all()
    hb = ev.filter(pl.col("reason") == "heartbeat")["iet"].to_numpy()
    assert np.all(hb >= heartbeat - 1e-9 * heartbeat)
