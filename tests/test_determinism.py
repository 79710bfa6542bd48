"""Determinism (issue 5, item 5): the same inputs give bit-identical frames across
repeated runs, thread counts and executors, on one build and machine.

Frames are compared twice: with :meth:`polars.DataFrame.equals` and byte for byte
(``to_numpy().tobytes()`` of every column, so that ``-0.0``/``0.0`` and NaN payloads
count too).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import random

import polars as pl
import pytest

import etsmc
from etsmc import Controller, Follower, Graph, Leader, Scenario, Trigger, presets

PARALLEL = 2 * 1024 + 100  # followers: above the harness' threshold for data parallelism


def swarm(n: int, *, seed: int, law: str = "local", t_end: float = 0.2, dt: float = 1e-3) -> Scenario:
    """A random tree from the leader plus extra edges, heterogeneous drifts."""
    rng = random.Random(seed)
    edges = []
    pinning = [0.0] * n
    for i in range(1, n + 1):
        parent = rng.randrange(0, i)  # 0 is the leader: every follower is reachable
        if parent == 0:
            pinning[i - 1] = rng.uniform(0.5, 2.0)
        else:
            edges.append((i, parent, rng.uniform(0.2, 1.5)))
        if i > 2 and rng.random() < 0.3:
            j = rng.randrange(1, i)
            if j != parent:
                edges.append((i, j, rng.uniform(0.2, 1.5)))
    drifts = ["0", "-0.5*x", "0.1*sin(x) + cos(2*pi*t)", "sin(x) + cos(exp(-x*t))"]
    return Scenario(
        leader=Leader(dynamics="cos(t) + 0.2*sin(x)", x0=0.0),
        followers=[Follower(dynamics=drifts[i % 4], x0=rng.uniform(-5, 5)) for i in range(n)],
        graph=Graph.from_edges(edges, pinning=pinning),
        controller=Controller(law=law, K=5.0, tau=0.5),
        trigger=Trigger.relative(0.5, 1e-3, signal="sigma"),
        t_end=t_end,
        dt=dt,
    )


def frame_bytes(frame: pl.DataFrame) -> dict[str, bytes | list[object]]:
    """Numeric columns as their bytes (nulls as NaN), others (``reason``) as values."""
    return {
        name: col.to_numpy().tobytes() if col.dtype.is_numeric() else col.to_list()
        for name, col in frame.to_dict().items()
    }


def assert_identical(a: pl.DataFrame | None, b: pl.DataFrame | None) -> None:
    assert (a is None) == (b is None)
    if a is None or b is None:
        return
    assert a.schema == b.schema
    assert a.equals(b)
    assert frame_bytes(a) == frame_bytes(b)


def assert_same_result(a: etsmc.Result, b: etsmc.Result) -> None:
    assert_identical(a.trajectory, b.trajectory)
    assert_identical(a.events, b.events)
    assert_identical(a.summary(), b.summary())


@pytest.mark.parametrize("case", ["nominal", "matched", "formation_mismatched"])
def test_repeated_runs_are_bit_identical(case: str) -> None:
    scenario = presets.sinha2017(case, dt=1e-3, t_end=2.0)
    first = etsmc.simulate(scenario)
    for _ in range(2):
        assert_same_result(first, etsmc.simulate(scenario))
    assert_same_result(first, etsmc.simulate(Scenario.from_dict(scenario.to_dict())))


@pytest.mark.parametrize("law", ["paper", "cancel", "local"])
def test_thread_counts_are_bit_identical_small(law: str) -> None:
    scenario = swarm(12, seed=1, law=law, t_end=1.0)
    one = etsmc.simulate(scenario, threads=1)
    assert_same_result(one, etsmc.simulate(scenario, threads=2))
    assert_same_result(one, etsmc.simulate(scenario))


def test_thread_counts_are_bit_identical_for_a_parallel_swarm() -> None:
    """Large enough for the data-parallel harness: 1, 2 and all threads agree bit for bit."""
    scenario = swarm(PARALLEL, seed=7)
    one = etsmc.simulate(scenario, threads=1)
    assert one.events is not None and one.events.height > PARALLEL  # it did fire
    assert_same_result(one, etsmc.simulate(scenario, threads=2))
    assert_same_result(one, etsmc.simulate(scenario, threads=2))
    assert_same_result(one, etsmc.simulate(scenario))


def test_event_log_of_a_parallel_swarm_is_in_step_and_agent_order_on_any_thread_count() -> None:
    """Each chunk of followers logs into a buffer of its own, appended in chunk order: on
    more threads than cores (chunks finishing in any order) the frames are the
    sequential run's, whose tick writes the log directly; the rows are in (step, agent)
    order and the summary's median is the frame's (polars' own median)."""
    scenario = swarm(5 * 1024 + 300, seed=3, t_end=0.05).with_overrides(record="events")
    one = etsmc.simulate(scenario, threads=1)
    events = one.events
    assert events is not None and events.height > scenario.n + 1000  # it fired after the initial samples
    assert events.select((pl.col("step").diff() > 0) | ((pl.col("step").diff() == 0) & (pl.col("agent").diff() > 0)))[
        1:
    ].to_series().all()
    # polars interpolates the middle two as a + (b - a) / 2: equal to the last bits.
    medians = events.group_by("agent").agg(pl.col("iet").median().alias("frame"))
    summary = one.summary().join(medians, on="agent", how="left")
    assert (summary["iet_median"].is_null() == summary["frame"].is_null()).all()
    close = (pl.col("iet_median") - pl.col("frame")).abs() <= 1e-12 * pl.col("frame").abs()
    assert summary.filter(pl.col("frame").is_not_null()).select(close).to_series().all()
    for threads in (2, 3, 8):
        assert_same_result(one, etsmc.simulate(scenario, threads=threads))


def test_threads_must_be_positive() -> None:
    with pytest.raises(etsmc.ConfigError) as err:
        etsmc.simulate(swarm(3, seed=0), threads=0)
    assert err.value.field == "threads"


OVERRIDES = etsmc.grid({"controller.K": [5.0, 15.0], "trigger.c0": [1e-4, 1e-2], "trigger.min_interval": [0.0, 2e-3]})


def test_sweeps_are_bit_identical_across_threads_and_executors() -> None:
    base = presets.sinha2017("matched", dt=1e-3, t_end=1.0)
    reference = etsmc.sweep(base, OVERRIDES, threads=1)
    assert reference["error"].null_count() == len(OVERRIDES)
    assert_identical(reference, etsmc.sweep(base, OVERRIDES, threads=2))
    assert_identical(reference, etsmc.sweep(base, OVERRIDES))
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        assert_identical(reference, etsmc.sweep(base, OVERRIDES, executor=pool, chunk_size=3))
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=context) as pool:
        assert_identical(reference, etsmc.sweep(base, OVERRIDES, executor=pool, chunk_size=4))


def test_sweeps_on_dask_are_bit_identical() -> None:
    distributed = pytest.importorskip("distributed")
    base = presets.sinha2017("matched", dt=1e-3, t_end=1.0)
    reference = etsmc.sweep(base, OVERRIDES, threads=1)
    with distributed.Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None) as client:
        assert_identical(reference, etsmc.sweep(base, OVERRIDES, executor=client, chunk_size=3))


def test_a_sweep_row_is_the_single_run() -> None:
    """The sweep computes each run exactly as simulate() does."""
    base = presets.sinha2017("matched", dt=1e-3, t_end=1.0)
    frame = etsmc.sweep(base, OVERRIDES[:3], threads=2)
    for row, overrides in zip(frame.iter_rows(named=True), OVERRIDES[:3], strict=True):
        summary = etsmc.simulate(base.with_overrides(overrides), record="summary").summary()
        assert row["events_total"] == summary["events"].sum()
        assert row["final_error_max"] == summary["final_error"].abs().max()
