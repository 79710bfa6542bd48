"""The centralized laws with every follower on a trigger of its own, against a NumPy loop.

The loop is written from README, Semantics and docs/scenario.md (`[controller]`,
`[trigger]`) only: at every grid time each follower evaluates its own rule on the
post-step state (its signal ``s``, the rate ``s'`` from the true right-hand side under the
held controls, the gap ``eps = s(t_last) - s``), and the firing followers then take row i
of the law computed from the current states. Four rules on two signals, in both modes,
one with a dwell time, so that a run mixes them as a sweep or a table can.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import Controller, Trigger, presets

from test_reference import H, K, TAU, X0, drift, leader_velocity
from test_reference import control as law  # the laws of docs/scenario.md, `[controller]`

DT, T_END = 1e-3, 2.0

TRIGGERS = [
    Trigger.sinha2017(g1=0.8, g2=0.8, c0=1e-4, c1=0.2499, beta=1.0),
    Trigger.static(0.05, signal="sigma"),
    Trigger.relative(0.2, 1e-3),
    Trigger.decaying(1e-3, 0.1, 2.0, signal="sigma", min_interval=5e-3),
]


def rhs(t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.concatenate([[leader_velocity(t, x[0])], drift(t, x[1:]) + u])


def signals(t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tracking error, its rate, sigma and its rate, every follower."""
    xdot = rhs(t, x, u)
    e, edot = x[1:] - x[0], xdot[1:] - xdot[0]
    return e, edot, H @ e, H @ edot


def fires(i: int, t: float, s: float, ds: float, s_last: float, t_last: float) -> bool:
    """Follower i's rule (docs/scenario.md, `[trigger]`)."""
    if i == 0:  # sinha2017, level
        return abs(0.8 * s + 0.8 * ds**2) - (1e-4 + 0.2499 * np.exp(-t)) >= 0
    if i == 1:  # static, level
        return abs(s) >= 0.05
    eps = s_last - s
    if i == 2:  # relative, gap
        return abs(eps) >= 0.2 * abs(s) + 1e-3
    h = 5e-3  # decaying, gap, with a dwell time
    return t - t_last >= h - 1e-9 * h and abs(eps) >= 1e-3 + 0.1 * np.exp(-2.0 * t)


def reference(name: str) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Final state and the events as (step, follower), follower numbered from 1."""
    steps = round(T_END / DT)
    x = X0.copy()
    u = law(name, 0.0, x)
    e, _, sigma, _ = signals(0.0, x, u)
    last_s = np.array([e[0], sigma[1], e[2], sigma[3]])
    last_t = np.zeros(4)
    events = [(0, i + 1) for i in range(4)]
    for k in range(steps):
        t = k * DT
        k1 = rhs(t, x, u)
        k2 = rhs(t + DT / 2, x + DT / 2 * k1, u)
        k3 = rhs(t + DT / 2, x + DT / 2 * k2, u)
        k4 = rhs(t + DT, x + DT * k3, u)
        x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = (k + 1) * DT
        e, de, sigma, dsigma = signals(t, x, u)
        s = np.array([e[0], sigma[1], e[2], sigma[3]])
        ds = np.array([de[0], dsigma[1], de[2], dsigma[3]])
        fired = [i for i in range(4) if fires(i, t, s[i], ds[i], last_s[i], last_t[i])]
        if fired:
            new = law(name, t, x)
            for i in fired:
                u[i] = new[i]
                last_s[i], last_t[i] = s[i], t
                events.append((k + 1, i + 1))
    return x, events


@pytest.mark.parametrize("name", ["paper", "cancel"])
def test_followers_on_four_triggers_match_numpy(name: str) -> None:
    base = presets.sinha2017(dt=DT, t_end=T_END).with_overrides(controller=Controller(law=name, K=K, tau=TAU))
    followers = [dataclasses.replace(f, trigger=tr) for f, tr in zip(base.followers, TRIGGERS)]
    result = etsmc.simulate(dataclasses.replace(base, followers=followers))
    x_ref, events_ref = reference(name)

    ev = result.events.sort("step", "agent")
    got = list(zip(ev["step"].to_list(), ev["agent"].to_list()))
    # Every rule fires more than at the start, so each one's decisions are compared.
    per_follower = ev.group_by("agent").len().sort("agent")["len"].to_list()
    assert len(per_follower) == 4 and min(per_follower) > 3, per_follower
    assert got == events_ref

    final = result.trajectory.filter(pl.col("t") == result.trajectory["t"].max()).sort("agent")
    np.testing.assert_allclose(final["x"].to_numpy(), x_ref, rtol=0, atol=1e-9)
