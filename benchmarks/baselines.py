"""The code a user would write without etsmc, written by us, for ``benchmarks/run.py``.

Both follow the reference semantics (README, Semantics) exactly, so that their results
can be checked against etsmc's before their times are compared:

- the grid ``t_k = k dt``; classical RK4 on every state with the controls held;
- at ``t = 0`` every follower samples; at every ``t_{k+1}`` every trigger is evaluated
  on the post-step state, with ``s'`` from the right-hand side under the held control;
  then all firing followers update together.

(a) :func:`paper_numpy`: the paper's example (its section V, the preset ``sinha2017``),
    law ``paper`` and trigger ``sinha2017`` on the tracking-error level; a Python loop
    over steps with NumPy vectors over the agents, the full trajectory in preallocated
    arrays.
(b) :func:`swarm_numpy`: N followers, law ``local`` (docs/scenario.md,
    ``[controller]``) and ``sinha2017`` on the gap of the local sliding variable,
    vectorized over the agents with NumPy and a ``scipy.sparse`` adjacency; records
    nothing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

PI = math.pi

# The paper's example.
ADJACENCY = np.array([[0, 0, 1, 0], [0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
PINNING = np.array([1.0, 1.0, 0.0, 0.0])
X0 = np.array([0.0, 10.0, -7.0, 4.0, -9.0])  # leader, then followers 1..4
K, TAU = 15.0, 0.5
G1, G2, C0, C1, BETA = 0.8, 0.8, 1e-4, 0.2499, 1.0


def leader_velocity(t: float, x0: Any) -> Any:
    """``v0 = u0(t) cos t + 0.2 sin x0`` with ``u0 = 2 cos(0.1 pi t) / (1 + exp(-t))``."""
    return 2.0 * np.cos(0.1 * PI * t) / (1.0 + np.exp(-t)) * np.cos(t) + 0.2 * np.sin(x0)


def drift(kind: int, t: float, x: Any) -> Any:
    """The paper's follower dynamics ``f_1 .. f_4`` (``kind`` 0..3), NumPy vectorized."""
    if kind == 0:
        return 0.1 * np.cbrt(np.sin(x)) + np.cos(2.0 * PI * t) ** 2 + np.exp(-t)
    if kind == 1:
        return 0.1 * np.sin(x) + np.cos(2.0 * PI * t)
    if kind == 2:
        return -x * np.cos(t) - np.sin(x) - np.cos(x)
    return np.sin(x) + np.cos(np.exp(-x * t))


def reaching(s: Any) -> Any:
    """``r(s) = K |s|^tau sign(s)``."""
    return K * np.abs(s) ** TAU * np.sign(s)


# -- (a) the paper's example, per-step loop -----------------------------------------


def _paper_f(t: float, x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Drifts of all five agents: the leader's v0, then f_1..f_4.

    Scalar functions from :mod:`math` (the C library's, as in the Rust core): NumPy's
    ufuncs round some of them differently in the last bit, and the closed loop, whose
    triggers sit at their thresholds, amplifies one such bit to 1e-3 within a second.
    """
    t = float(t)
    x0, x1, x2, x3, x4 = x.tolist()
    out[0] = 2.0 * math.cos(0.1 * PI * t) / (1.0 + math.exp(-t)) * math.cos(t) + 0.2 * math.sin(x0)
    out[1] = 0.1 * math.cbrt(math.sin(x1)) + math.cos(2.0 * PI * t) ** 2 + math.exp(-t)
    out[2] = 0.1 * math.sin(x2) + math.cos(2.0 * PI * t)
    out[3] = -x3 * math.cos(t) - math.sin(x3) - math.cos(x3)
    out[4] = math.sin(x4) + math.cos(math.exp(-x4 * t))
    return out


def paper_numpy(t_end: float = 10.0, dt: float = 1e-4) -> dict[str, np.ndarray]:
    """The paper's example (law ``paper``, trigger ``sinha2017`` on ``e_i``), full record.

    Returns the trajectory as arrays over the grid: ``t`` (n+1), ``x`` (n+1, 5; column 0
    is the leader), ``e``, ``sigma``, ``u`` (n+1, 4), and the event count per follower.
    """
    n = round(t_end / dt)
    h = np.diag(ADJACENCY.sum(axis=1) + PINNING) - ADJACENCY  # H = L + B
    ts = np.arange(n + 1) * dt
    xs = np.empty((n + 1, 5))
    es = np.empty((n + 1, 4))
    sigmas = np.empty((n + 1, 4))
    us = np.empty((n + 1, 4))
    events = np.zeros(4, dtype=np.int64)
    x = X0.copy()
    u = np.zeros(5)  # u[0] = 0: the leader has no control
    f = np.empty(5)
    k1, k2, k3, k4 = (np.empty(5) for _ in range(4))
    for k in range(n + 1):
        t = ts[k]
        if k > 0:
            t0 = ts[k - 1]
            k1[:] = _paper_f(t0, x, f) + u
            k2[:] = _paper_f(t0 + 0.5 * dt, x + 0.5 * dt * k1, f) + u
            k3[:] = _paper_f(t0 + 0.5 * dt, x + 0.5 * dt * k2, f) + u
            k4[:] = _paper_f(t, x + dt * k3, f) + u
            x += dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        _paper_f(t, x, f)
        xdot = f + u
        e = x[1:] - x[0]
        sigma = h @ e
        if k == 0:
            fired = np.ones(4, dtype=bool)
        else:
            edot = xdot[1:] - xdot[0]
            fired = np.abs(G1 * e + G2 * edot**2) - (C0 + C1 * np.exp(-BETA * t)) >= 0.0
        if fired.any():
            new = -np.linalg.solve(h, reaching(sigma) + f[1:] - f[0])  # LU, as the core
            u[1:][fired] = new[fired]
            events += fired
        xs[k] = x
        es[k] = e
        sigmas[k] = sigma
        us[k] = u[1:]
    return {"t": ts, "x": xs, "e": es, "sigma": sigmas, "u": us, "events": events}


# -- (b) a swarm under the local law, vectorized ------------------------------------


def swarm_numpy(
    edges: np.ndarray,
    pinning: np.ndarray,
    x0: np.ndarray,
    *,
    steps: int,
    dt: float,
    leader_x0: float = 0.0,
) -> dict[str, np.ndarray]:
    """N followers with the paper's dynamics assigned cyclically (follower i has
    ``f_((i-1) mod 4 + 1)``), law ``local``, ``sinha2017`` with the paper's numbers on
    the gap of the local sliding variable ``sigma_i``.

    ``edges`` is an (E, 3) array of ``(i, j, a_ij)`` with followers 1..N. Returns the
    final states and the event count per follower.
    """
    import scipy.sparse as sp

    n = x0.size
    a = sp.csr_matrix((edges[:, 2], (edges[:, 0].astype(np.int64) - 1, edges[:, 1].astype(np.int64) - 1)), (n, n))
    b = np.asarray(pinning, dtype=float)
    w = np.asarray(a.sum(axis=1)).ravel() + b  # d_i + b_i
    groups = [np.arange(kind, n, 4) for kind in range(4)]

    def f_followers(t: float, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        for kind, idx in enumerate(groups):
            out[idx] = drift(kind, t, x[idx])
        return out

    x = np.asarray(x0, dtype=float).copy()
    x_lead = float(leader_x0)
    u = np.zeros(n)
    f = np.empty(n)
    scratch = np.empty(n)
    # Broadcasts before the first update: the initial states with zero velocity.
    pub_x = x.copy()
    pub_v = np.zeros(n)
    s_ref = np.zeros(n)
    events = np.zeros(n, dtype=np.int64)
    for k in range(steps + 1):
        t = k * dt
        if k > 0:
            t0 = (k - 1) * dt
            h2 = 0.5 * dt
            l1 = leader_velocity(t0, x_lead)
            k1 = f_followers(t0, x, scratch) + u
            l2 = leader_velocity(t0 + h2, x_lead + h2 * l1)
            k2 = f_followers(t0 + h2, x + h2 * k1, scratch) + u
            l3 = leader_velocity(t0 + h2, x_lead + h2 * l2)
            k3 = f_followers(t0 + h2, x + h2 * k2, scratch) + u
            l4 = leader_velocity(t, x_lead + dt * l3)
            k4 = f_followers(t, x + dt * k3, scratch) + u
            x += dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
            x_lead += dt / 6.0 * (l1 + 2.0 * (l2 + l3) + l4)
        v0 = leader_velocity(t, x_lead)
        f_followers(t, x, f)
        ref_x = a @ pub_x + b * x_lead
        ref_v = a @ pub_v + b * v0
        sigma = w * x - ref_x
        if k == 0:
            fired = np.ones(n, dtype=bool)
        else:
            sigma_dot = w * (f + u) - ref_v
            gap = s_ref - sigma
            fired = np.abs(G1 * gap + G2 * sigma_dot**2) - (C0 + C1 * math.exp(-BETA * t)) >= 0.0
        idx = np.flatnonzero(fired)
        if idx.size:
            s_ref[idx] = sigma[idx]
            u[idx] = (ref_v[idx] - reaching(sigma[idx])) / w[idx] - f[idx]
            pub_x[idx] = x[idx]  # alpha = 0
            pub_v[idx] = f[idx] + u[idx]
            events[idx] += 1
    return {"x": x, "x_leader": np.array([x_lead]), "events": events}
