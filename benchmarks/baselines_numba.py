"""The numba loops a user would write without etsmc, written by us, for ``benchmarks/run.py``.

The same reference semantics as ``baselines.py`` (README, Semantics): the grid
``t_k = k dt``, classical RK4 with the controls held, every trigger evaluated on the
post-step state, all firing followers updated together. Compiled with ``numba.njit``
(``parallel=True`` and ``prange`` where the work is parallel; no ``fastmath``, so the
arithmetic is IEEE as in etsmc). numba calls LLVM's ``sin``, ``cos``, ``exp``, ``pow``
and ``cbrt``, which round differently from etsmc's in the last bit for some arguments;
triggers that sit at their thresholds amplify that, so these agree with etsmc to a
tolerance (event counts within 0.1 %), not bit for bit.

(e) :func:`swarm_numba`: the swarm of (b) (law ``local``, ``sinha2017`` on the gap of
    the local sliding variable), one ``prange`` over the followers per RK4 step and per
    tick, the time-only terms once per stage; records nothing.
(f) :func:`paper_sweep_numba`: the paper's example (law ``paper``, ``sinha2017`` on
    ``e_i``) written out by hand, one run per ``K``, ``prange`` over the runs; returns
    each run's event total and largest final error.
(g) :func:`paper_numba`: the same run alone, recording what etsmc's full recording holds:
    the trajectory rows (``t``, ``agent``, ``x``, ``e``, ``sigma``, ``u`` of the leader
    and the four followers at every grid time) and the event log (``agent``, ``k``,
    ``step``, ``t``, ``iet``, ``s``, ``g``, ``u``).

Needs ``pip install ".[bench]"`` (numba); ``run.py`` skips these with a note without it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange

from baselines import ADJACENCY, BETA, C0, C1, G1, G2, K, PINNING, TAU, X0

PI = math.pi


@njit(cache=True)
def _leader_velocity(t: float, x0: float) -> float:
    return 2.0 * math.cos(0.1 * PI * t) / (1.0 + math.exp(-t)) * math.cos(t) + 0.2 * math.sin(x0)


@njit(cache=True)
def _time_terms(t: float) -> tuple[float, float, float, float]:
    """The followers' time-only terms at ``t``: cos(2 pi t)^2, exp(-t), cos(2 pi t), cos t."""
    c = math.cos(2.0 * PI * t)
    return c**2, math.exp(-t), c, math.cos(t)


@njit(cache=True)
def _drift(kind: int, t: float, x: float, tt: tuple[float, float, float, float]) -> float:
    """The paper's ``f_1 .. f_4`` (``kind`` 0..3) with the time-only terms ``tt``."""
    if kind == 0:
        return 0.1 * np.cbrt(math.sin(x)) + tt[0] + tt[1]
    if kind == 1:
        return 0.1 * math.sin(x) + tt[2]
    if kind == 2:
        return -x * tt[3] - math.sin(x) - math.cos(x)
    return math.sin(x) + math.cos(math.exp(-x * t))


@njit(cache=True)
def _reaching(k_gain: float, s: float) -> float:
    """``r(s) = K |s|^tau sign(s)``; ``|s|^0.5`` as ``sqrt`` (as etsmc does for tau = 0.5)."""
    p = math.sqrt(abs(s)) if TAU == 0.5 else abs(s) ** TAU
    return k_gain * p * np.sign(s)


# -- (e) the swarm ------------------------------------------------------------------


@njit(parallel=True, cache=True)
def _swarm_run(
    indptr: np.ndarray,
    indices: np.ndarray,
    weights: np.ndarray,
    b: np.ndarray,
    x: np.ndarray,
    x_lead: float,
    steps: int,
    dt: float,
) -> tuple[np.ndarray, float, np.ndarray]:
    n = x.size
    w = np.empty(n)
    for i in range(n):
        w[i] = weights[indptr[i] : indptr[i + 1]].sum() + b[i]  # d_i + b_i
    u = np.zeros(n)
    f = np.empty(n)
    s_ref = np.zeros(n)
    events = np.zeros(n, dtype=np.int64)
    # Broadcasts before the first update: the initial states with zero velocity.
    pub_x = x.copy()
    pub_v = np.zeros(n)
    next_x = np.empty(n)
    next_v = np.empty(n)
    h2 = 0.5 * dt
    for k in range(steps + 1):
        t = k * dt
        if k > 0:
            t0 = (k - 1) * dt
            tm = t0 + h2
            mid = _time_terms(tm)
            end = _time_terms(t)
            l1 = _leader_velocity(t0, x_lead)
            l2 = _leader_velocity(tm, x_lead + h2 * l1)
            l3 = _leader_velocity(tm, x_lead + h2 * l2)
            l4 = _leader_velocity(t, x_lead + dt * l3)
            for i in prange(n):
                kind = i % 4
                xi, ui = x[i], u[i]
                k1 = f[i] + ui  # the drift at t0, from the tick
                k2 = _drift(kind, tm, xi + h2 * k1, mid) + ui
                k3 = _drift(kind, tm, xi + h2 * k2, mid) + ui
                k4 = _drift(kind, t, xi + dt * k3, end) + ui
                x[i] = xi + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
            x_lead += dt / 6.0 * (l1 + 2.0 * (l2 + l3) + l4)
        v0 = _leader_velocity(t, x_lead)
        now = _time_terms(t)
        threshold = C0 + C1 * math.exp(-BETA * t)
        for i in prange(n):
            fi = _drift(i % 4, t, x[i], now)
            f[i] = fi
            ref_x = 0.0
            ref_v = 0.0
            for q in range(indptr[i], indptr[i + 1]):
                j = indices[q]
                ref_x += weights[q] * pub_x[j]
                ref_v += weights[q] * pub_v[j]
            ref_x += b[i] * x_lead
            ref_v += b[i] * v0
            sigma = w[i] * x[i] - ref_x
            if k == 0:
                fired = True
            else:
                sigma_dot = w[i] * (fi + u[i]) - ref_v
                gap = s_ref[i] - sigma
                fired = abs(G1 * gap + G2 * sigma_dot**2) - threshold >= 0.0
            if fired:
                s_ref[i] = sigma
                u[i] = (ref_v - _reaching(K, sigma)) / w[i] - fi
                next_x[i] = x[i]  # alpha = 0
                next_v[i] = fi + u[i]
                events[i] += 1
            else:
                next_x[i] = pub_x[i]
                next_v[i] = pub_v[i]
        # All followers updated together: the new broadcasts are seen from the next tick.
        pub_x, next_x = next_x, pub_x
        pub_v, next_v = next_v, pub_v
    return x, x_lead, events


def csr(edges: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(indptr, indices, weights)`` of the in-neighbours of followers 0..n-1 from an (E, 3)
    array of ``(i, j, a_ij)`` with followers 1..N (rows in edge order)."""
    rows = edges[:, 0].astype(np.int64) - 1
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return indptr, edges[order, 1].astype(np.int64) - 1, edges[order, 2].astype(np.float64)


def swarm_numba(
    edges: np.ndarray, pinning: np.ndarray, x0: np.ndarray, *, steps: int, dt: float, leader_x0: float = 0.0
) -> dict[str, np.ndarray]:
    """(e): the swarm of :func:`baselines.swarm_numpy` as numba ``prange`` loops. Returns the
    final states and the event count per follower."""
    n = x0.size
    indptr, indices, weights = csr(edges, n)
    x, x_lead, events = _swarm_run(
        indptr, indices, weights, np.asarray(pinning, dtype=np.float64), np.array(x0, dtype=np.float64),
        float(leader_x0), steps, dt,
    )  # fmt: skip
    return {"x": x, "x_leader": np.array([x_lead]), "events": events}


# -- (f), (g) the paper's example ---------------------------------------------------


@njit(cache=True)
def _paper_drifts(t: float, x: np.ndarray, out: np.ndarray) -> None:
    """Drifts of all five agents: the leader's v0, then f_1..f_4."""
    tt = _time_terms(t)
    out[0] = _leader_velocity(t, x[0])
    for i in range(4):
        out[i + 1] = _drift(i, t, x[i + 1], tt)


@njit(cache=True)
def _lu(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LU factors of ``a`` with partial pivoting (in one matrix) and the row order."""
    n = a.shape[0]
    m = a.copy()
    perm = np.arange(n)
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[p, c]):
                p = r
        if p != c:
            for q in range(n):
                m[c, q], m[p, q] = m[p, q], m[c, q]
            perm[c], perm[p] = perm[p], perm[c]
        for r in range(c + 1, n):
            m[r, c] /= m[c, c]
            for q in range(c + 1, n):
                m[r, q] -= m[r, c] * m[c, q]
    return m, perm


@njit(cache=True)
def _solve(lu: np.ndarray, perm: np.ndarray, rhs: np.ndarray, y: np.ndarray) -> None:
    """``y = a^-1 rhs`` from the factors of :func:`_lu`."""
    n = rhs.size
    for r in range(n):
        s = rhs[perm[r]]
        for q in range(r):
            s -= lu[r, q] * y[q]
        y[r] = s
    for r in range(n - 1, -1, -1):
        s = y[r]
        for q in range(r + 1, n):
            s -= lu[r, q] * y[q]
        y[r] = s / lu[r, r]


@njit(cache=True)
def _paper_run(
    k_gain: float,
    steps: int,
    dt: float,
    h: np.ndarray,
    traj: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    log: np.ndarray,
) -> tuple[int, int, float]:
    """One run of the paper's example. With the trajectory columns ``traj`` (``t``,
    ``agent``, ``x``, ``e``, ``sigma``, ``u``; 5 (steps + 1) rows each, empty: not
    recorded) it writes etsmc's long form (agents 0..4 at every grid time, NaN on the
    leader's rows), and with ``log`` of shape (4 (steps + 1), 8) the events (agent, k,
    step, t, iet, s, g, u). Returns the rows logged, the events and the largest final
    |e_i|."""
    record = traj[0].size > 0
    t_col, agent_col, x_col, e_col, sigma_col, u_col = traj
    lu, perm = _lu(h)
    x = X0.copy()
    u = np.zeros(5)  # u[0] = 0: the leader has no control
    f = np.empty(5)
    st = np.empty(5)
    k1, k2, k3, k4 = np.empty(5), np.empty(5), np.empty(5), np.empty(5)
    e = np.empty(4)
    sigma = np.empty(4)
    g = np.zeros(4)
    rhs = np.empty(4)
    new = np.empty(4)
    events = np.zeros(4, dtype=np.int64)
    last_t = np.zeros(4)
    fired = np.zeros(4, dtype=np.bool_)
    n_log = 0
    h2 = 0.5 * dt
    for k in range(steps + 1):
        t = k * dt
        if k > 0:
            t0 = (k - 1) * dt
            for a in range(5):
                k1[a] = f[a] + u[a]  # the drifts at t0, from the tick
                st[a] = x[a] + h2 * k1[a]
            _paper_drifts(t0 + h2, st, k2)
            for a in range(5):
                k2[a] += u[a]
                st[a] = x[a] + h2 * k2[a]
            _paper_drifts(t0 + h2, st, k3)
            for a in range(5):
                k3[a] += u[a]
                st[a] = x[a] + dt * k3[a]
            _paper_drifts(t, st, k4)
            for a in range(5):
                k4[a] += u[a]
                x[a] += dt / 6.0 * (k1[a] + 2.0 * (k2[a] + k3[a]) + k4[a])
        _paper_drifts(t, x, f)
        threshold = C0 + C1 * math.exp(-BETA * t)
        any_fired = False
        for i in range(4):
            e[i] = x[i + 1] - x[0]
        for i in range(4):
            s = 0.0
            for j in range(4):
                s += h[i, j] * e[j]
            sigma[i] = s
            if k == 0:
                fired[i] = True
                g[i] = 0.0
            else:
                edot = (f[i + 1] + u[i + 1]) - f[0]
                g[i] = abs(G1 * e[i] + G2 * edot**2) - threshold
                fired[i] = g[i] >= 0.0
            any_fired |= fired[i]
        if any_fired:
            for i in range(4):
                rhs[i] = _reaching(k_gain, sigma[i]) + f[i + 1] - f[0]
            _solve(lu, perm, rhs, new)
            for i in range(4):
                if fired[i]:
                    u[i + 1] = -new[i]
                    if record:
                        row = log[n_log]
                        row[0] = i + 1
                        row[1] = events[i]
                        row[2] = k
                        row[3] = t
                        row[4] = t - last_t[i] if events[i] > 0 else np.nan
                        row[5] = abs(e[i])
                        row[6] = g[i]
                        row[7] = u[i + 1]
                        n_log += 1
                    events[i] += 1
                    last_t[i] = t
        if record:
            q = 5 * k
            for a in range(5):
                t_col[q + a] = t
                agent_col[q + a] = a
                x_col[q + a] = x[a]
            e_col[q] = sigma_col[q] = u_col[q] = np.nan  # the leader's row
            for i in range(4):
                e_col[q + 1 + i] = e[i]
                sigma_col[q + 1 + i] = sigma[i]
                u_col[q + 1 + i] = u[i + 1]
    worst = 0.0
    for i in range(4):
        worst = max(worst, abs(e[i]))
    return n_log, events.sum(), worst


def _h() -> np.ndarray:
    return np.diag(ADJACENCY.sum(axis=1) + PINNING) - ADJACENCY  # H = L + B


def _no_trajectory() -> tuple[np.ndarray, ...]:
    empty = np.empty(0)
    return empty, np.empty(0, dtype=np.uint32), empty, empty, empty, empty


@njit(parallel=True, cache=True)
def _paper_sweep(
    ks: np.ndarray, steps: int, dt: float, h: np.ndarray, none: tuple[np.ndarray, ...], no_log: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    runs = ks.size
    events = np.zeros(runs, dtype=np.int64)
    final = np.zeros(runs)
    for r in prange(runs):
        _, ev, worst = _paper_run(ks[r], steps, dt, h, none, no_log)
        events[r] = ev
        final[r] = worst
    return events, final


def paper_sweep_numba(ks: np.ndarray, *, t_end: float, dt: float) -> dict[str, np.ndarray]:
    """(f): one run of the paper's example per gain in ``ks``, ``prange`` over the runs.
    Returns each run's event total (``events_total``) and largest final |e_i|
    (``final_error_max``)."""
    steps = round(t_end / dt)
    ks = np.asarray(ks, dtype=np.float64)
    events, final = _paper_sweep(ks, steps, dt, _h(), _no_trajectory(), np.empty((0, 8)))
    return {"events_total": events, "final_error_max": final}


def paper_numba(t_end: float = 10.0, dt: float = 1e-4, k_gain: float = K) -> dict[str, Any]:
    """(g): the paper's example alone, recording etsmc's full-recording rows: the
    trajectory columns in etsmc's long form (``t``, ``agent``, ``x``, ``e``, ``sigma``,
    ``u``) and the event log's (an array of rows ``agent, k, step, t, iet, s, g, u``)."""
    steps = round(t_end / dt)
    rows = 5 * (steps + 1)
    traj = (np.empty(rows), np.empty(rows, dtype=np.uint32), *(np.empty(rows) for _ in range(4)))
    log = np.empty((4 * (steps + 1), 8))
    n_log, events, _ = _paper_run(k_gain, steps, dt, _h(), traj, log)
    names = ("t", "agent", "x", "e", "sigma", "u")
    return {"trajectory": dict(zip(names, traj, strict=True)), "events": log[:n_log], "events_total": events}
