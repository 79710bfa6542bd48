"""Finite-time convergence against the closed form of the reaching law.

Single integrators (``dx/dt = u``), a constant leader at 0, every follower pinned and
no edges: H = I, sigma_i = e_i, and with law ``cancel`` under ``periodic(dt)`` every
follower obeys ``de/dt = -K |e|^tau sign(e)`` sampled and held at every step. In
continuous time that reaches ``|e| = a`` from ``e0`` at ``t*(e0) - t*(a)`` with
``t*(a) = |a|^(1-tau) / (K (1-tau))``. Held over a step the rate is the one at the
step's start, the largest over the step, so the discrete error is never behind the
continuous one (the step map is monotone above the band below), and it is ahead by
at most about ``(tau/2) dt ln(e0/a)`` (first order in dt); the parameters below keep
that under one step. Once ``|e| <= (K dt)^(1/(1-tau))`` it stays there: the error
chatters in that band.
"""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import etsmc
from etsmc import Controller, Follower, Graph, Leader, Scenario, Trigger


def t_star(a: float, k: float, tau: float) -> float:
    return abs(a) ** (1 - tau) / (k * (1 - tau))


def integrators(e0: list[float], k: float, tau: float, dt: float, t_end: float) -> Scenario:
    return Scenario(
        leader=Leader(dynamics="0", x0=0.0),
        followers=[Follower(dynamics="0", x0=e) for e in e0],
        graph=Graph.from_edges([], pinning=[1.0] * len(e0)),
        controller=Controller(law="cancel", K=k, tau=tau),
        trigger=Trigger.periodic(dt),
        t_end=t_end,
        dt=dt,
    )


def errors(result: etsmc.Result) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    traj = result.trajectory.filter(pl.col("agent") > 0).sort("agent", "t")
    return {
        a: (g["t"].to_numpy(), np.abs(g["e"].to_numpy()))
        for (a,), g in traj.group_by("agent", maintain_order=True)
    }


@pytest.mark.parametrize(
    ("k", "tau", "dt", "tol"),
    [(15.0, 0.5, 1e-3, 0.05), (5.0, 0.3, 1e-3, 0.02), (2.0, 0.7, 5e-4, 0.01), (8.0, 0.5, 2e-4, 1e-3)],
)
def test_first_passage_and_band(k: float, tau: float, dt: float, tol: float) -> None:
    band = (k * dt) ** (1 / (1 - tau))
    assert tol > 10 * band
    e0 = [1.0, -0.5, 0.2, -2.0]
    t_end = t_star(max(map(abs, e0)), k, tau) + 0.2
    result = etsmc.simulate(integrators(e0, k, tau, dt, t_end))
    for agent, (t, err) in errors(result).items():
        a0 = e0[agent - 1]
        expected = t_star(a0, k, tau) - t_star(tol, k, tau)
        assert (tau / 2) * math.log(abs(a0) / tol) < 2, "outside the bound this test relies on"
        first = t[np.argmax(err <= tol)]
        assert expected - 2 * dt <= first <= expected + dt, (agent, first, expected)
        assert np.all(err[t >= first] <= tol)
        # the band is reached and never left
        inside = np.argmax(err <= band)
        assert err[inside] <= band and t[inside] <= t_star(a0, k, tau) + 2 * dt
        assert np.all(err[inside:] <= band * (1 + 1e-12))


@settings(max_examples=25, deadline=None)
@given(
    e0=st.floats(0.05, 5.0),
    sign=st.sampled_from([-1.0, 1.0]),
    k=st.floats(1.0, 20.0),
    tau=st.floats(0.2, 0.8),
)
def test_convergence_time_bound(e0: float, sign: float, k: float, tau: float) -> None:
    """Invariant: the error is inside the chattering band by t*(e0) + 2 dt, and stays."""
    dt = 1e-3
    band = (k * dt) ** (1 / (1 - tau))
    t_end = t_star(e0, k, tau) + 0.05
    _, (t, err) = next(iter(errors(etsmc.simulate(integrators([sign * e0], k, tau, dt, t_end))).items()))
    reached = err <= band
    assert reached.any()
    first = int(np.argmax(reached))
    assert t[first] <= t_star(e0, k, tau) + 2 * dt
    assert np.all(err[first:] <= band * (1 + 1e-12))
