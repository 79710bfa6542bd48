"""The compiled module etsmc._etsmc and the frames built from it (etsmc._frames).

Scenario dicts are written by hand here, in the scenario format (docs/scenario.md), so
these tests exercise the binding alone.
"""

from __future__ import annotations

import copy
import math
import os
import signal
import threading
import time
from typing import Any

import numpy as np
import polars as pl
import pytest

from etsmc import _etsmc, _frames

INF = float("inf")


def trigger(rule: str = "periodic", **params: float) -> dict[str, Any]:
    return {"rule": rule, **(params or {"h": 0.01}), "signal": "tracking", "min_interval": 0.0, "max_interval": INF}


def follower(x0: list[float]) -> dict[str, Any]:
    m = len(x0)
    dynamics = ["0.1*sin(x)"] if m == 1 else [f"0.1*sin(x[{c}])" for c in range(m)]
    return {"dynamics": dynamics, "x0": x0, "offset": [0.0] * m, "disturbance": ["0"] * m, "trigger": None}


def desc(*, n: int = 2, m: int = 1, t_end: float = 1.0, dt: float = 1e-3, record: str = "full") -> dict[str, Any]:
    """A leader and a chain of n followers (1 pinned, i + 1 listens to i), cancel law."""
    adjacency = [[1.0 if j == i - 1 else 0.0 for j in range(n)] for i in range(n)]
    x0 = [[float(i + 1) * (-1) ** i + 0.5 * c for c in range(m)] for i in range(n)]
    return {
        "simulation": {"t_end": t_end, "dt": dt, "record_every": 1, "record": record, "settle_tol": 1e-3},
        "definitions": {"w": "0.5"},
        "leader": {
            "dynamics": ["w*cos(t)"] * m if m == 1 else [f"w*cos(t + {c})" for c in range(m)],
            "x0": [0.0] * m,
            "disturbance": ["0"] * m,
        },
        "followers": [follower(x0[i]) for i in range(n)],
        "graph": {"adjacency": adjacency, "pinning": [1.0] + [0.0] * (n - 1)},
        "controller": {"law": "cancel", "K": 5.0, "tau": 0.5},
        "trigger": trigger(),
    }


def run(d: dict[str, Any]) -> Any:
    """The compiled module's run of a scenario dict."""
    return _etsmc.simulate(_etsmc.Spec(d))


def check(d: dict[str, Any]) -> Any:
    return _etsmc.check(d)


def values_address(s: pl.Series) -> int:
    """Address of a numeric Series' values buffer (private polars API, by version)."""
    get = getattr(s, "_get_buffer_info", None)  # polars 1.x
    return get()[0] if get is not None else s._s.as_single_ptr()  # polars 2.x


# ----------------------------------------------------------------------------- frames


def test_frame_schemas_m1() -> None:
    raw = run(desc())
    assert (raw.m, raw.n, raw.dt, raw.steps) == (1, 2, 1e-3, 1000)
    traj = _frames.trajectory_frame(raw)
    assert traj is not None
    assert traj.schema == pl.Schema(
        {"t": pl.Float64, "agent": pl.UInt32, "x": pl.Float64, "e": pl.Float64, "sigma": pl.Float64, "u": pl.Float64}
    )
    assert traj.height == 1001 * 3
    events = _frames.events_frame(raw)
    assert events is not None
    assert events.schema == pl.Schema(
        {
            "agent": pl.UInt32,
            "k": pl.UInt32,
            "step": pl.Int32,
            "t": pl.Float64,
            "iet": pl.Float64,
            "iet_steps": pl.Int32,
            "reason": pl.Enum(["init", "trigger", "heartbeat", "zeno"]),
            "s": pl.Float64,
            "g": pl.Float64,
            "u": pl.Float64,
        }
    )
    summary = _frames.summary_frame(raw)
    assert summary.columns == [
        "agent",
        "events",
        "events_per_step",
        "iet_min",
        "iet_median",
        "iet_max",
        "settling_time",
        "final_error",
        "rms_error",
        "rms_error_tail",
        "control_effort",
    ]
    assert summary["agent"].dtype == pl.UInt32
    assert summary["events"].dtype == pl.UInt64
    assert all(summary[c].dtype == pl.Float64 for c in summary.columns[2:])
    assert summary["agent"].to_list() == [1, 2]


def test_frame_schemas_m2() -> None:
    raw = run(desc(m=2, t_end=0.1))
    traj = _frames.trajectory_frame(raw)
    assert traj is not None
    assert traj.columns == ["t", "agent", "x_0", "x_1", "e_0", "e_1", "sigma_0", "sigma_1", "u_0", "u_1"]
    events = _frames.events_frame(raw)
    assert events is not None
    assert events.columns == ["agent", "k", "step", "t", "iet", "iet_steps", "reason", "s", "g", "u_0", "u_1"]
    leader = traj.filter(pl.col("agent") == 0)
    for c in ("e_0", "e_1", "sigma_0", "sigma_1", "u_0", "u_1"):
        assert leader[c].null_count() == leader.height


def test_leader_rows_and_nulls() -> None:
    traj = _frames.trajectory_frame(run(desc()))
    assert traj is not None
    # Rows per recorded time: agent 0 (the leader) then the followers in order.
    assert traj["agent"].to_list()[:6] == [0, 1, 2, 0, 1, 2]
    is_leader = traj["agent"] == 0
    for c in ("e", "sigma", "u"):
        assert (traj[c].is_null() == is_leader).all(), c
    assert traj["x"].null_count() == 0
    assert traj["t"].null_count() == 0
    # e = x_i - x_0 on the follower rows (no offsets), from the frame itself.
    t0 = traj.filter(pl.col("t") == 0.0)
    assert t0["e"].to_list() == [None, 1.0, -2.0]


def test_events_iet_null_only_at_k0() -> None:
    events = _frames.events_frame(run(desc()))
    assert events is not None
    assert (events["iet"].is_null() == (events["k"] == 0)).all()
    first = events.filter(pl.col("k") == 0)
    assert first["agent"].to_list() == [1, 2]
    assert first["reason"].cast(pl.String).to_list() == ["init", "init"]
    later = events.filter(pl.col("k") > 0)
    assert set(later["reason"].cast(pl.String)) == {"trigger"}
    # periodic(h = 0.01) on dt = 1e-3 over 1 s: init plus 100 events per follower.
    assert events.group_by("agent").len().sort("agent")["len"].to_list() == [101, 101]
    assert later["iet"].to_numpy() == pytest.approx(0.01, rel=1e-9)


def test_heartbeat_reason() -> None:
    d = desc(t_end=0.5)
    d["trigger"] = trigger("static", c0=1e9) | {"max_interval": 0.1}
    events = _frames.events_frame(run(d))
    assert events is not None
    assert set(events.filter(pl.col("k") > 0)["reason"].cast(pl.String)) == {"heartbeat"}


def test_record_modes() -> None:
    raw = run(desc(record="events"))
    assert raw.trajectory_columns() is None
    assert _frames.trajectory_frame(raw) is None
    assert raw.events_columns() is not None
    raw = run(desc(record="summary"))
    assert raw.trajectory_columns() is None and raw.events_columns() is None
    assert _frames.events_frame(raw) is None
    summary = _frames.summary_frame(raw)
    assert summary.height == 2
    # Everything but the median (which needs every inter-event time) is as with events.
    full = _frames.summary_frame(run(desc(record="events")))
    assert summary["iet_median"].is_null().all() and full["iet_median"].is_not_null().all()
    assert summary.drop("iet_median").equals(full.drop("iet_median"))


def test_columns_are_made_once_and_read_only() -> None:
    raw = run(desc())
    a, b = raw.trajectory_columns(), raw.trajectory_columns()
    assert a is not None and b is not None
    assert a is not b  # a fresh dict each call ...
    assert all(a[k] is b[k] for k in a)  # ... of the same arrays
    assert not a["x"].flags.writeable
    with pytest.raises(ValueError):
        a["x"][0] = 1.0


# -------------------------------------------------------------------------- zero copy


def test_trajectory_floats_share_rust_buffers() -> None:
    raw = run(desc())
    cols = raw.trajectory_columns()
    traj = _frames.trajectory_frame(raw)
    assert cols is not None and traj is not None
    for name in ("t", "x", "e", "sigma", "u", "agent"):
        assert values_address(traj[name]) == cols[name].ctypes.data, name
    events = _frames.events_frame(raw)
    ev = raw.events_columns()
    assert events is not None and ev is not None
    assert values_address(events["iet"]) == ev["iet"].ctypes.data


def _rss() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_building_a_large_frame_does_not_copy() -> None:
    n = 40
    d = desc(n=n, t_end=10.0, dt=1e-4)
    d["trigger"] = trigger(h=0.1)
    raw = run(d)
    cols = raw.trajectory_columns()
    assert cols is not None
    column_bytes = cols["x"].nbytes
    assert column_bytes == (100_000 + 1) * (n + 1) * 8  # ~33 MB per column
    _frames.trajectory_frame(run(desc(t_end=0.01)))  # warm polars up
    before = _rss()
    traj = _frames.trajectory_frame(raw)
    grown = _rss() - before
    assert traj is not None and traj.height == cols["x"].size
    # A copy of the four float columns alone would add 4 * column_bytes; the null
    # bitmaps of e, sigma and u add 3 * column_bytes / 64.
    assert grown < column_bytes / 2, (grown, column_bytes)


# ----------------------------------------------------------------------------- errors


def test_exception_tree() -> None:
    assert issubclass(_etsmc.ConfigError, ValueError)
    assert issubclass(_etsmc.ConfigError, _etsmc.EtsmcError)
    assert issubclass(_etsmc.GraphError, _etsmc.ConfigError)
    assert issubclass(_etsmc.ExpressionError, _etsmc.ConfigError)
    assert issubclass(_etsmc.SimulationError, _etsmc.EtsmcError)
    assert not issubclass(_etsmc.SimulationError, ValueError)
    assert issubclass(_etsmc.EtsmcError, Exception)
    for cls in (_etsmc.EtsmcError, _etsmc.ConfigError, _etsmc.GraphError, _etsmc.SimulationError):
        assert cls.__module__ == "etsmc._etsmc"


def test_unknown_rule() -> None:
    d = desc()
    d["trigger"]["rule"] = "sometimes"
    with pytest.raises(_etsmc.ConfigError) as info:
        run(d)
    assert info.value.field == "trigger.rule"
    assert "sometimes" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_follower_trigger_field() -> None:
    d = desc()
    d["followers"][1]["trigger"] = trigger("static", c0=0.1, h=1.0)
    with pytest.raises(_etsmc.ConfigError) as info:
        run(d)
    assert info.value.field == "followers[2].trigger.h"


def test_bad_expression() -> None:
    d = desc()
    d["followers"][1]["dynamics"] = ["0.1*sin(x) + $"]
    with pytest.raises(_etsmc.ExpressionError) as info:
        run(d)
    assert info.value.field == "followers[2].dynamics"
    assert info.value.column == len("0.1*sin(x) + $")


def test_unreachable_graph() -> None:
    d = desc(n=3)
    d["graph"]["adjacency"] = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]  # 3 hears nobody
    with pytest.raises(_etsmc.GraphError) as info:
        run(d)
    assert info.value.field == "graph"
    assert info.value.unreachable == [3]
    assert "[3]" in str(info.value)
    report = check(d)
    assert report["reachable"] is False
    assert report["unreachable"] == [3]
    assert any("not reachable" in w for w in report["warnings"])


def test_check_report() -> None:
    # The paper's graph (README, "Where we deviate from the paper, and why"):
    # eig(L) = {0, 1, 1, 1}, so lambda_2 = 1.
    d = desc(n=4)
    d["graph"] = {
        "adjacency": np.array([[0, 0, 1, 0], [0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float),
        "pinning": [1.0, 1.0, 0.0, 0.0],
    }
    d["trigger"] = trigger("sinha2017", g1=0.8, g2=0.8, c0=1e-4, c1=0.2499, beta=1.0)
    report = check(d)
    assert report["reachable"] is True and report["unreachable"] == []
    assert [re for re, _ in report["eig_l"]] == pytest.approx([0.0, 1.0, 1.0, 1.0], abs=1e-6)  # a Jordan block: ~sqrt(eps)
    assert report["lambda2"] == pytest.approx(1.0)
    assert any("beta" in w for w in report["warnings"])  # beta = 1 is not in (0, 1)


def test_edges_graph() -> None:
    d = desc(n=3)
    d["graph"] = {"edges": [[2, 1, 1.0], [3, 2, 0.5]], "pinning": [1.0, 0.0, 0.0]}
    assert check(d)["reachable"] is True
    d["graph"]["edges"] = np.array([[2, 1, 1.0]])  # integral floats are fine
    assert check(d)["unreachable"] == [3]
    d["graph"]["edges"] = [[2.5, 1, 1.0]]
    with pytest.raises(_etsmc.ConfigError) as info:
        check(d)
    assert info.value.field == "graph.edges[0][0]"


def test_non_finite_state() -> None:
    d = desc()
    d["followers"][1]["dynamics"] = ["1/(x-x)"]
    with pytest.raises(_etsmc.SimulationError) as info:
        run(d)
    err = info.value
    assert err.agent == 2
    assert err.t == pytest.approx(1e-3)
    assert math.isnan(err.value)
    assert isinstance(err.partial, _etsmc.Result)
    traj = _frames.trajectory_frame(err.partial)
    assert traj is not None and traj.height == 3  # the rows at t = 0


def test_blow_up_of_the_leader() -> None:
    d = desc(t_end=1.0)
    d["leader"]["dynamics"] = ["x^2*1e300"]
    d["leader"]["x0"] = [1.0]
    with pytest.raises(_etsmc.SimulationError) as info:
        run(d)
    err = info.value
    assert err.agent == 0
    assert not math.isfinite(err.value)
    assert 0 < err.t < 1.0
    assert err.partial is not None and err.partial.steps < 1000
    cols = err.partial.trajectory_columns()
    assert cols is not None and cols["t"].size > 0


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (("simulation", "dt"), "0.001", "simulation.dt"),
        (("simulation", "record_every"), True, "simulation.record_every"),
        (("simulation", "record"), "everything", "simulation.record"),
        (("followers", 0, "x0"), "1.0", "followers[1].x0"),
        (("followers", 1, "dynamics"), 1, "followers[2].dynamics"),
        (("leader", "x0"), ["a"], "leader.x0[0]"),
        (("controller", "K"), None, "controller.K"),
        (("trigger", "params"), [1.0], "trigger.params"),
        (("trigger", "h"), "1", "trigger.h"),
        (("graph", "pinning"), [1.0], "graph.pinning"),
        (("graph", "adjacency"), [[0, 0], [1]], "graph.adjacency[1]"),
        (("graph", "colour"), "red", "graph.colour"),
    ],
)
def test_conversion_errors_name_the_key(path: tuple[Any, ...], value: Any, field: str) -> None:
    d = copy.deepcopy(desc())
    target = d
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    with pytest.raises(_etsmc.ConfigError) as info:
        run(d)
    assert info.value.field == field


def test_missing_key() -> None:
    d = desc()
    del d["simulation"]["dt"]
    with pytest.raises(_etsmc.ConfigError, match="missing") as info:
        run(d)
    assert info.value.field == "simulation.dt"
    with pytest.raises(_etsmc.ConfigError):
        run([1, 2])  # type: ignore[arg-type]


def test_panic_becomes_etsmc_error() -> None:
    with pytest.raises(_etsmc.EtsmcError, match="boom"):
        _etsmc._panic_for_tests("boom")


def test_rule_parameters() -> None:
    assert "sinha2017" in _etsmc.RULES
    assert _etsmc.rule_parameters("periodic") == [("h", None)]
    assert _etsmc.rule_parameters("dynamic")[-1] == ("eta0", 0.0)
    assert _etsmc.rule_parameters("nope") is None


# ----------------------------------------------------------------------------- Ctrl-C


def test_ctrl_c_stops_a_run_promptly() -> None:
    d = desc(t_end=200.0, dt=1e-5, record="summary")  # 2e7 steps: ~10 s uninterrupted
    sent: list[float] = []

    def interrupt() -> None:
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.3, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            run(d)
        stopped = time.perf_counter()
    finally:
        timer.cancel()
        timer.join()
    assert sent, "the run ended before the signal was sent"
    assert stopped - sent[0] < 0.2


def test_the_interpreter_is_released_during_a_run() -> None:
    # About 2 s: long against a pause of this thread by the machine (a shared VM can
    # stall it for a few tenths of a second), short against the test suite.
    d = desc(t_end=10.0, dt=5e-6, record="summary")
    worker = threading.Thread(target=_etsmc.simulate, args=(_etsmc.Spec(d),))
    start = time.perf_counter()
    worker.start()
    last, gap = time.perf_counter(), 0.0
    while worker.is_alive():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
    took = time.perf_counter() - start
    worker.join()
    assert took > 0.3
    # Holding the GIL would freeze this loop for the whole run.
    assert gap < took / 3, (gap, took)
