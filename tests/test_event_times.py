"""A sampled run's event times, which the run does not store (README, Data): ``t`` and
``iet`` are computed from ``step`` when the result is made; they must be the bits the
run's own grid times have, checked here against NumPy and the trajectory."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import generators, presets


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.fixture(scope="module", params=["paper", "swarm"])
def run(request: pytest.FixtureRequest) -> etsmc.Result:
    if request.param == "paper":
        # dt = 1e-3 is not exact in binary: step * dt differs from a sum of steps.
        scenario = presets.sinha2017(dt=1e-3, t_end=1.0)
        return etsmc.simulate(scenario, record="full")
    # 3000 followers: more than one chunk of the parallel tick, on two threads.
    scenario = generators.swarm(3000, dt=7e-4, t_end=0.07, seed=3)
    return etsmc.simulate(scenario, record="full", threads=2)


def test_t_is_step_times_dt_bit_for_bit(run: etsmc.Result) -> None:
    ev = run.events
    assert ev is not None and ev.height > run.n
    step = ev["step"].to_numpy()
    expected = step.astype(np.float64) * run.dt  # NumPy's product, apart from the core
    assert np.array_equal(_bits(ev["t"].to_numpy()), _bits(expected))


def test_t_is_a_grid_time_of_the_trajectory(run: etsmc.Result) -> None:
    ev, traj = run.events, run.trajectory
    assert ev is not None and traj is not None
    # The trajectory's rows of agent 1 are at every grid time, in order: row k is t_k.
    grid = traj.filter(pl.col("agent") == 1)["t"].to_numpy()
    assert grid.size == run.steps + 1
    step = ev["step"].to_numpy().astype(np.int64)
    assert np.array_equal(_bits(ev["t"].to_numpy()), _bits(grid[step]))


def test_iet_is_the_difference_of_the_two_event_times(run: etsmc.Result) -> None:
    ev = run.events
    assert ev is not None
    agent = ev["agent"].to_numpy()
    t = ev["t"].to_numpy()
    order = np.argsort(agent, kind="stable")  # each follower's events in time order
    a, ts = agent[order], t[order]
    first = np.r_[True, a[1:] != a[:-1]]
    expected = np.where(first, np.nan, ts - np.r_[np.nan, ts[:-1]])
    got = ev["iet"].to_numpy()[order]  # null at k = 0 reads as NaN
    assert np.array_equal(np.isnan(got), first)
    assert np.array_equal(_bits(got[~first]), _bits(expected[~first]))


def test_the_summary_agrees_with_the_logged_times(run: etsmc.Result) -> None:
    # The run's iet_min / iet_max come from its own event times (the statistics it
    # keeps while it runs); the log's iet, computed afterwards, must have the same
    # extremes, and the summary's median is the median of the log's values.
    ev = run.events
    assert ev is not None
    per = ev.filter(pl.col("k") > 0).group_by("agent").agg(
        pl.col("iet").min().alias("lo"), pl.col("iet").max().alias("hi"), pl.col("iet").alias("all")
    )
    summary = run.summary().join(per, on="agent")
    assert summary.height > 0
    assert np.array_equal(_bits(summary["iet_min"].to_numpy()), _bits(summary["lo"].to_numpy()))
    assert np.array_equal(_bits(summary["iet_max"].to_numpy()), _bits(summary["hi"].to_numpy()))
    medians = np.array([np.median(np.asarray(v)) for v in summary["all"].to_list()])
    assert np.array_equal(_bits(summary["iet_median"].to_numpy()), _bits(medians))


def test_a_located_run_keeps_its_own_times() -> None:
    scenario = presets.sinha2017(dt=1e-3, t_end=0.2).with_overrides(events="located", on_zeno="regularize", zeno_dwell=1.5e-3)
    ev = etsmc.simulate(scenario, record="events").events
    assert ev is not None and ev.height > 4
    t, step = ev["t"].to_numpy(), ev["step"].to_numpy()
    off_grid = t != step.astype(np.float64) * 1e-3
    assert off_grid.any()  # located times fall between grid points
    # The grid index is the interval the event falls in.
    assert (step.astype(np.float64) * 1e-3 <= t + 1e-15).all()


def test_a_run_too_long_for_the_logs_u32_steps_is_refused() -> None:
    # 5e9 steps: more than the log's u32 step column holds; refused before it starts
    # (the budget let through: the estimate itself is fine).
    long = presets.sinha2017().with_overrides(record="events", dt=1e-9, t_end=5.0)
    assert etsmc._etsmc.estimate(long._spec)["events_bytes_max"] > 0
    with pytest.raises(etsmc.ConfigError) as info:
        etsmc.simulate(long, memory_budget=2**62)
    assert info.value.field == "simulation.record" and "4294967294" in str(info.value)
