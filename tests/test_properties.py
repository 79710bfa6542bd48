"""Hypothesis properties on random reachable graphs and random parameters (issue 5).

Graphs: a random tree rooted at the leader (each follower hears the leader or an
earlier follower), random extra edges among followers, random weights, and random
extra pinning, so every follower is reachable by construction.

- ``H = L + B`` is nonsingular (numpy), the scenario check agrees, and its eig(L)
  is numpy's; taking the pinning away makes every follower unreachable.
- Inter-event times are >= ``min_interval``; a follower has at most ``steps + 1``
  events; events are numbered 0, 1, ... with the initial sample first.
- With the ``cancel`` law, ``periodic(dt)`` and single integrators, every follower
  enters the band ``(K dt)^(1/(1-tau))`` by ``t*(a) + 2 dt`` with
  ``t*(a) = |a|^(1-tau) / (K (1-tau))`` and stays there: for the tracking errors when
  every follower is pinned (``b = 1``) and there are no edges, and for the sliding
  variable ``sigma = H e`` on any random reachable graph (``sigma' = -r(sigma)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import polars as pl
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import etsmc
from etsmc import Controller, Follower, Graph, Leader, Scenario, Trigger

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DRIFTS = ["0", "-x", "0.1*sin(x) + cos(2*pi*t)", "-0.5*x + sin(t)", "sin(x) + cos(exp(-x*t))"]


@dataclass(frozen=True)
class RandomGraph:
    n: int
    edges: tuple[tuple[int, int, float], ...]
    pinning: tuple[float, ...]

    def graph(self, dense: bool) -> Graph:
        g = Graph.from_edges(self.edges, pinning=self.pinning)
        return Graph.from_adjacency(g.to_adjacency(), self.pinning) if dense else g

    def laplacian(self) -> np.ndarray:
        a = self.graph(dense=False).to_adjacency()
        return np.diag(a.sum(axis=1)) - a

    def h(self) -> np.ndarray:
        return self.laplacian() + np.diag(self.pinning)


@st.composite
def reachable_graphs(draw: st.DrawFn, max_n: int = 8) -> RandomGraph:
    n = draw(st.integers(1, max_n))
    weight = st.floats(0.1, 2.0)
    edges: dict[tuple[int, int], float] = {}
    pinning = [0.0] * n
    for i in range(1, n + 1):
        parent = draw(st.integers(0, i - 1))  # 0: the leader
        if parent == 0:
            pinning[i - 1] = draw(weight)
        else:
            edges[(i, parent)] = draw(weight)
    for i, j in draw(st.lists(st.tuples(st.integers(1, n), st.integers(1, n)), max_size=2 * n)):
        if i != j:
            edges[(i, j)] = draw(weight)
    for i in draw(st.lists(st.integers(1, n), max_size=n)):
        pinning[i - 1] = draw(weight)
    return RandomGraph(n, tuple((i, j, w) for (i, j), w in sorted(edges.items())), tuple(pinning))


def scenario(
    g: RandomGraph,
    *,
    drifts: list[str],
    x0: list[float],
    law: str,
    trigger: Trigger,
    t_end: float,
    dt: float,
    k: float = 5.0,
    tau: float = 0.5,
    leader: str = "cos(t)",
    dense: bool = False,
) -> Scenario:
    return Scenario(
        leader=Leader(dynamics=leader, x0=0.0),
        followers=[Follower(dynamics=f, x0=x) for f, x in zip(drifts, x0, strict=True)],
        graph=g.graph(dense),
        controller=Controller(law=law, K=k, tau=tau),
        trigger=trigger,
        t_end=t_end,
        dt=dt,
    )


# ----------------------------------------------------------------------------- H


@SETTINGS
@given(g=reachable_graphs(max_n=12), dense=st.booleans())
def test_h_is_nonsingular_on_reachable_graphs(g: RandomGraph, dense: bool) -> None:
    h = g.h()
    assert np.linalg.matrix_rank(h) == g.n
    assert abs(np.linalg.det(h)) > 0
    s = scenario(g, drifts=["0"] * g.n, x0=[1.0] * g.n, law="cancel", trigger=Trigger.periodic(1e-2),
                 t_end=0.1, dt=1e-2, dense=dense)  # fmt: skip
    report = s.check()
    assert report.reachable and report.unreachable == ()
    # eig(L): L's eigenvalues. Random trees with equal weights make L defective (Jordan
    # blocks), where any solver's eigenvalues carry errors of order eps^(1/k); compare
    # backward errors instead: L - lambda I is (numerically) singular for each lambda.
    lap = g.laplacian()
    scale = max(1.0, np.abs(lap).sum(axis=1).max())
    assert len(report.eig_l) == g.n
    for z in report.eig_l:
        smallest = np.linalg.svd(lap - z * np.eye(g.n), compute_uv=False)[-1]
        assert smallest <= 1e-9 * scale, (z, smallest)
    assert sum(report.eig_l).real == pytest.approx(np.trace(lap), abs=1e-9 * scale * g.n)
    assert min(z.real for z in report.eig_l) == pytest.approx(0.0, abs=1e-6)  # L 1 = 0
    if g.n > 1:
        assert report.lambda2 == sorted(z.real for z in report.eig_l)[1]
    # Without the leader's pinning nobody is reachable, and H = L is singular.
    unpinned = s.with_overrides(graph=Graph.from_edges(g.edges, pinning=[0.0] * g.n))
    assert np.linalg.matrix_rank(g.laplacian()) < g.n
    assert unpinned.check().unreachable == tuple(range(1, g.n + 1))
    with pytest.raises(etsmc.GraphError):
        etsmc.simulate(unpinned)


# ----------------------------------------------------------------------------- events

TRIGGERS = st.one_of(
    st.builds(lambda c0: ("static", {"c0": c0}), st.floats(1e-3, 0.5)),
    st.builds(lambda d, c0: ("relative", {"delta": d, "c0": c0}), st.floats(0.05, 0.9), st.floats(0.0, 1e-2)),
    st.builds(lambda c0, c1, b: ("decaying", {"c0": c0, "c1": c1, "beta": b}),
              st.floats(1e-4, 1e-2), st.floats(0.0, 0.5), st.floats(0.1, 2.0)),  # fmt: skip
    st.builds(lambda h: ("periodic", {"h": h}), st.floats(1e-3, 0.05)),
    st.builds(lambda c0: ("sinha2017", {"g1": 0.8, "g2": 0.8, "c0": c0, "c1": 0.25, "beta": 0.5}),
              st.floats(1e-4, 1e-2)),  # fmt: skip
    st.builds(lambda d, lam, th: ("dynamic", {"delta": d, "lambda": lam, "theta": th}),
              st.floats(0.05, 0.9), st.floats(0.1, 5.0), st.floats(0.1, 5.0)),  # fmt: skip
)
DT = 1e-3


@SETTINGS
@given(
    g=reachable_graphs(),
    data=st.data(),
    law=st.sampled_from(["paper", "cancel", "local"]),
    rule=TRIGGERS,
    dwell=st.one_of(st.just(0.0), st.floats(0.0, 0.05)),
    heartbeat=st.one_of(st.just(math.inf), st.floats(0.06, 0.3)),
)
def test_event_invariants_on_random_graphs(
    g: RandomGraph, data: st.DataObject, law: str, rule: tuple[str, dict[str, float]], dwell: float, heartbeat: float
) -> None:
    name, params = rule
    all_pinned = all(b > 0 for b in g.pinning)
    signal = "sigma" if law == "local" and not all_pinned else data.draw(st.sampled_from(["tracking", "sigma"]))
    trigger = Trigger(rule=name, params=params, signal=signal, min_interval=dwell, max_interval=heartbeat)
    drifts = data.draw(st.lists(st.sampled_from(DRIFTS), min_size=g.n, max_size=g.n))
    x0 = data.draw(st.lists(st.floats(-5, 5), min_size=g.n, max_size=g.n))
    s = scenario(g, drifts=drifts, x0=x0, law=law, trigger=trigger, t_end=0.4, dt=DT)
    result = etsmc.simulate(s, record="events")
    ev = result.events
    assert ev is not None
    per_agent = ev.group_by("agent").agg(
        pl.len().alias("count"), pl.col("k").sort().alias("k"), pl.col("reason").sort_by("k").first().alias("first")
    )
    assert sorted(per_agent["agent"].to_list()) == list(range(1, g.n + 1))
    for row in per_agent.iter_rows(named=True):
        assert 1 <= row["count"] <= result.steps + 1
        assert row["k"] == list(range(row["count"]))
        assert row["first"] == "init"
    iet = ev["iet"].drop_nulls().to_numpy()
    assert np.all(iet >= dwell - 1e-9 * max(dwell, DT))
    assert np.all(iet >= DT * (1 - 1e-9))  # at most one event per step
    if math.isfinite(heartbeat):
        assert np.all(iet <= heartbeat + DT * (1 + 1e-9))


# ----------------------------------------------------------------------------- closed form


def t_star(a: float, k: float, tau: float) -> float:
    return abs(a) ** (1 - tau) / (k * (1 - tau))


def assert_in_band_after_t_star(t: np.ndarray, s: np.ndarray, k: float, tau: float, dt: float) -> None:
    """``|s|`` is inside the band from ``t*(s(0)) + 2 dt`` on (and from its first entry)."""
    band = (k * dt) ** (1 / (1 - tau))
    bound = band * (1 + 1e-6)  # rounding of sigma = H (x - x0 - alpha): ~1e-15 absolute
    after = t >= t_star(s[0], k, tau) + 2 * dt
    assert after.any()
    assert np.all(np.abs(s[after]) <= bound), (np.abs(s[after]).max(), band)
    first = int(np.argmax(np.abs(s) <= band))
    assert np.all(np.abs(s[first:]) <= bound)


# K dt >= 2.5e-3 and tau <= 0.6 keep the band above 3e-7, far above rounding.
CLOSED_FORM = dict(k=st.floats(5.0, 20.0), tau=st.floats(0.2, 0.6), dt=st.sampled_from([5e-4, 1e-3, 2e-3]))


@SETTINGS
@given(e0=st.lists(st.floats(-5.0, 5.0).filter(lambda v: abs(v) > 1e-3), min_size=1, max_size=6), **CLOSED_FORM)
def test_errors_stay_in_the_closed_form_band_after_t_star(e0: list[float], k: float, tau: float, dt: float) -> None:
    n = len(e0)
    g = RandomGraph(n, (), (1.0,) * n)
    t_end = max(t_star(a, k, tau) for a in e0) + 10 * dt
    s = scenario(g, drifts=["0"] * n, x0=e0, law="cancel", trigger=Trigger.periodic(dt), t_end=t_end, dt=dt,
                 k=k, tau=tau, leader="0")  # fmt: skip
    traj = etsmc.simulate(s).trajectory.filter(pl.col("agent") > 0).sort("agent", "t")
    for (agent,), rows in traj.group_by("agent", maintain_order=True):
        e = rows["e"].to_numpy()
        assert e[0] == e0[agent - 1]
        assert_in_band_after_t_star(rows["t"].to_numpy(), e, k, tau, dt)


@SETTINGS
@given(g=reachable_graphs(max_n=6), data=st.data(), **CLOSED_FORM)
def test_sigma_stays_in_the_closed_form_band_on_random_graphs(
    g: RandomGraph, data: st.DataObject, k: float, tau: float, dt: float
) -> None:
    """Cancel law, periodic(dt): sigma' = -r(sigma) componentwise, held per step, for any
    H; single integrators and a leader moving at a constant speed keep that exact."""
    e0 = np.array(data.draw(st.lists(st.floats(-2.0, 2.0), min_size=g.n, max_size=g.n)))
    sigma0 = g.h() @ e0
    t_end = max(t_star(a, k, tau) for a in sigma0) + 10 * dt
    s = scenario(g, drifts=["0"] * g.n, x0=list(e0), law="cancel", trigger=Trigger.periodic(dt, signal="sigma"),
                 t_end=t_end, dt=dt, k=k, tau=tau, leader="0.5")  # fmt: skip
    traj = etsmc.simulate(s).trajectory.filter(pl.col("agent") > 0).sort("agent", "t")
    for (agent,), rows in traj.group_by("agent", maintain_order=True):
        sigma = rows["sigma"].to_numpy()
        assert sigma[0] == pytest.approx(sigma0[agent - 1], rel=1e-12, abs=1e-12)
        assert_in_band_after_t_star(rows["t"].to_numpy(), sigma, k, tau, dt)


def test_check_returns_on_a_defective_laplacian() -> None:
    """Found by the scenario fuzzer (crates/etsmc-core/tests/proptest_desc.rs): this
    reachable graph's Laplacian (triangular, eigenvalue 1 three times) once sent the
    eigenvalue solver into an endless loop. Run in a child process, so a hang fails."""
    import subprocess
    import sys

    code = """if True:
        from etsmc import Controller, Follower, Graph, Leader, Scenario, Trigger
        edges = [(2, 1, 1.0), (3, 1, 1.0), (4, 1, 1.0), (5, 1, 1.0639499001272905), (5, 2, 1.0)]
        s = Scenario(
            leader=Leader(dynamics="0", x0=0.0),
            followers=[Follower(dynamics="0", x0=1.0) for _ in range(5)],
            graph=Graph.from_edges(edges, pinning=[1.0, 0.0, 0.0, 0.0, 0.0]),
            controller=Controller(law="cancel", K=5.0, tau=0.5),
            trigger=Trigger.periodic(1e-2), t_end=0.1, dt=1e-2,
        )
        report = s.check()
        print(report.reachable, sorted(round(z.real, 4) for z in report.eig_l))
    """
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=10)
    except subprocess.TimeoutExpired:
        pytest.fail("Scenario.check() did not return within 10 s")
    assert proc.returncode == 0, proc.stderr
    reachable, eig = proc.stdout.split(" ", 1)
    assert reachable == "True"
    assert eig.strip() in ("[0.0, 1.0, 1.0, 1.0, 2.0639]", "[]")
