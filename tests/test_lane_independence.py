"""A follower's numbers are its own (README, Performance: SIMD elementary functions): they
do not depend on the lane it occupies in the evaluator's SIMD blocks, on how full its
block is, on the thread count, or on whether it ran alone, in a swarm or in a sweep.

The swarm's followers are pinned to the leader and hear no one else, so each one's run
is exactly that of a one-follower scenario; their states span [-40, 40], so neighbouring
lanes of a block need different range reductions in ``sin``/``cos``/``tan``.
"""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import Controller, Follower, Graph, Leader, Scenario, Trigger

KINDS = [
    "sin(x) + 0.3*cos(x*t) - 0.1*x",
    "exp(-abs(x))*tan(0.05*x) + 0.01*cbrt(x) - 0.2*x",
    "0.1*atan2(x, 1 + t) + 0.5*sinh(0.01*x)^3 - log(1 + x^2)*0.05",
]
N = 37  # blocks of 16: two full, one of 5 for the first kind's followers


def scenario(x0s: list[float], kinds: list[int], pinning: list[float]) -> Scenario:
    return Scenario(
        leader=Leader(dynamics="cos(t) + 0.2*sin(x)", x0=1.0),
        followers=[Follower(dynamics=KINDS[k], x0=x) for x, k in zip(x0s, kinds, strict=True)],
        graph=Graph.from_edges([], pinning=pinning),
        controller=Controller(law="local", K=4.0, tau=0.5),
        trigger=Trigger.relative(0.4, 1e-3, signal="sigma"),
        t_end=0.3,
        dt=1e-3,
    )


def swarm_parts(n: int, seed: int) -> tuple[list[float], list[int], list[float]]:
    rng = np.random.default_rng(seed)
    x0s = [float(v) for v in rng.uniform(-40.0, 40.0, n)]
    kinds = [int(k) for k in rng.integers(0, len(KINDS), n)]
    pinning = [float(v) for v in rng.uniform(0.5, 2.0, n)]
    return x0s, kinds, pinning


def rows(result: etsmc.Result, agent: int) -> dict[str, bytes]:
    frame = result.trajectory.filter(pl.col("agent") == agent).drop("agent")
    return {name: frame[name].to_numpy().tobytes() for name in frame.columns}


def events(result: etsmc.Result, agent: int) -> dict[str, bytes]:
    frame = result.events.filter(pl.col("agent") == agent).drop("agent")
    return {
        name: frame[name].to_numpy().tobytes() if frame[name].dtype.is_numeric() else frame[name].to_list()
        for name in frame.columns
    }


def test_each_follower_of_a_swarm_equals_its_run_alone_byte_for_byte() -> None:
    x0s, kinds, pinning = swarm_parts(N, seed=1)
    swarm = etsmc.simulate(scenario(x0s, kinds, pinning))
    assert swarm.events.height > 2 * N, "the triggers fire"
    for i in range(N):
        alone = etsmc.simulate(scenario([x0s[i]], [kinds[i]], [pinning[i]]))
        assert rows(swarm, i + 1) == rows(alone, 1), f"follower {i + 1} (kind {kinds[i]})"
        assert events(swarm, i + 1) == events(alone, 1), f"events of follower {i + 1}"


def test_a_reordered_swarm_gives_each_follower_the_same_bytes() -> None:
    # The same followers in another order sit in other lanes and blocks.
    x0s, kinds, pinning = swarm_parts(N, seed=2)
    order = list(np.random.default_rng(3).permutation(N))
    a = etsmc.simulate(scenario(x0s, kinds, pinning))
    b = etsmc.simulate(scenario([x0s[k] for k in order], [kinds[k] for k in order], [pinning[k] for k in order]))
    for new, old in enumerate(order):
        assert rows(b, new + 1) == rows(a, int(old) + 1)


@pytest.mark.parametrize("threads", [1, 2])
def test_a_large_swarm_does_not_depend_on_the_thread_count(threads: int) -> None:
    # Above the harness' threshold for data parallelism (2048 followers).
    x0s, kinds, pinning = swarm_parts(2300, seed=4)
    s = scenario(x0s, kinds, pinning).with_overrides(t_end=0.05)
    got = etsmc.simulate(s, threads=threads)
    ref = etsmc.simulate(s, threads=1)
    for agent in (1, 17, 1000, 2300):
        assert rows(got, agent) == rows(ref, agent)
    alone = etsmc.simulate(scenario([x0s[999]], [kinds[999]], [pinning[999]]).with_overrides(t_end=0.05))
    assert rows(got, 1000) == rows(alone, 1)


def test_a_sweep_run_equals_the_run_alone() -> None:
    x0s, kinds, pinning = swarm_parts(8, seed=5)
    base = scenario([x0s[0]], [kinds[0]], [pinning[0]])
    runs = [{"followers[1].x0": x} for x in x0s]
    frame = etsmc.sweep(base, runs)
    for k, x in enumerate(x0s):
        alone = etsmc.simulate(base.with_overrides({"followers[1].x0": x})).summary()
        row = frame.row(k, named=True)
        assert row["final_error_max"] == alone["final_error"][0]
        assert row["rms_error_max"] == alone["rms_error"][0]
        assert row["events_total"] == alone["events"][0]


def test_every_run_of_a_batched_paper_sweep_equals_the_run_alone() -> None:
    """Runs of one model are stepped together in a sweep (README, Performance: sweeps);
    each must still be the run alone, whatever its batch holds: other gains, trigger
    families and parameters, initial states, end times."""
    from etsmc import presets

    base = presets.sinha2017(dt=1e-3, t_end=1.0)
    runs: list[dict[str, object]] = []
    for k in range(40):
        run: dict[str, object] = {"controller.K": 5.0 + 0.6 * k, "followers[2].x0": -7.0 + 0.25 * k}
        if k % 3 == 1:
            run["trigger"] = {"rule": "periodic", "h": 0.002 + 0.0005 * k}
        if k % 5 == 2:
            run["t_end"] = 0.6
        if k % 4 == 3:
            run["controller.tau"] = 0.3 + 0.01 * k
        runs.append(run)
    for threads in (1, 2):
        frame = etsmc.sweep(base, runs, threads=threads)
        assert frame["error"].null_count() == len(runs)
        for row, run in zip(frame.iter_rows(named=True), runs, strict=True):
            s = etsmc.simulate(base.with_overrides(run), record="summary").summary()
            want = {
                "events_total": s["events"].sum(),
                "final_error_max": s["final_error"].max(),
                "rms_error_max": s["rms_error"].max(),
                "rms_error_tail_max": s["rms_error_tail"].max(),
                "iet_min": s["iet_min"].min(),
            }
            assert {name: row[name] for name in want} == want, (threads, run)
            # A sum of the followers' efforts: polars' group-by sums in another order.
            assert row["control_effort_total"] == pytest.approx(s["control_effort"].sum(), rel=1e-15, abs=0)
