"""The ``located`` comparison of ``run.py``: located events against SciPy's solve_ivp
with event functions (the tool a user would pick: restarted in Python at every event,
since it has no state reset), and the paper's example located against sampled.

- Six followers on a chain (follower i + 1 hears i), all pinned, drifts ``-x_i`` plus a forcing, law
  ``cancel``, trigger ``static`` on the tracking-error gap: a few hundred events in
  T = 10. Both integrate with Dormand-Prince 5(4) at rtol = 1e-8, atol = 1e-10 (etsmc
  ``method = "dopri5"``, SciPy ``RK45``); event counts and the first events' times are
  compared. Goal: etsmc >= 100x faster.
- The paper's example with ``on_zeno = "regularize"`` (its rule is Zeno at once) at
  dt = 1e-4, located (``dopri5`` and ``rk4``) against the sampled run.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

import etsmc
from etsmc import Scenario, presets

N = 6
K, TAU, C = 2.0, 0.5, 0.05
X0 = [0.0, 2.0, -1.5, 1.0, -0.5, 0.7, -2.0]
ADJ = np.zeros((N, N))
for i in range(1, N):
    ADJ[i, i - 1] = 1.0
PIN = np.ones(N)
H = np.diag(ADJ.sum(1)) - ADJ + np.diag(PIN)
TOL = {"rtol": 1e-8, "atol": 1e-10}


def scenario(t_end: float) -> Scenario:
    return Scenario.from_dict(
        {
            "simulation": {"t_end": t_end, "dt": 0.1, "events": "located", "record": "events", **TOL},
            "graph": {"adjacency": ADJ.tolist(), "pinning": PIN.tolist()},
            "leader": {"dynamics": "cos(t)", "x0": X0[0]},
            "followers": [{"dynamics": f"-x + 0.3*sin({i + 1}*t)", "x0": X0[1 + i]} for i in range(N)],
            "controller": {"law": "cancel", "K": K, "tau": TAU},
            "trigger": {"rule": "static", "c0": C, "mode": "gap"},
        }
    )


def scipy_events(t_end: float) -> list[tuple[int, float]]:
    """The same closed loop with solve_ivp (RK45): one terminal event function per
    follower, restarted at every event; all followers whose gap reached c fire."""
    u = np.zeros(N)
    k = np.arange(1, N + 1)

    def drift(t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([[math.cos(t)], -x[1:] + 0.3 * np.sin(k * t)])

    def update(fired: np.ndarray, t: float, x: np.ndarray) -> None:
        f = drift(t, x)
        sigma = H @ (x[1:] - x[0])
        r = K * np.abs(sigma) ** TAU * np.sign(sigma)
        new = -f[1:] + f[0] - np.linalg.solve(H, r)
        u[fired] = new[fired]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return drift(t, x) + np.concatenate([[0.0], u])

    x = np.array(X0)
    update(np.ones(N, bool), 0.0, x)
    s_ref = x[1:] - x[0]
    events = [(i + 1, 0.0) for i in range(N)]
    fns = []
    for i in range(N):
        fn = lambda t, z, i=i: abs(s_ref[i] - (z[1 + i] - z[0])) - C  # noqa: E731
        fn.terminal, fn.direction = True, 1
        fns.append(fn)
    t = 0.0
    while t < t_end:
        sol = solve_ivp(rhs, (t, t_end), x, method="RK45", events=fns, **TOL)
        hits = [(te[0], i) for i, te in enumerate(sol.t_events) if len(te)]
        if not hits:
            break
        t, first = min(hits)
        x = sol.y_events[first][0]
        gap = np.abs(s_ref - (x[1:] - x[0])) - C
        fired = gap >= -1e-9
        fired[first] = True
        update(fired, t, x)
        s_ref[fired] = (x[1:] - x[0])[fired]
        events += [(i + 1, t) for i in np.flatnonzero(fired)]
    return events


def bench_located(quick: bool) -> dict[str, Any]:
    t_end = 2.0 if quick else 10.0
    sc = scenario(t_end)
    start = time.perf_counter()
    ev = etsmc.simulate(sc).events
    etsmc_seconds = time.perf_counter() - start
    reps = 1
    while etsmc_seconds * reps < 0.5:  # a best-of over enough repetitions
        reps *= 2
    best = min(_timed(lambda: etsmc.simulate(sc)) for _ in range(reps))
    start = time.perf_counter()
    ref = scipy_events(t_end)
    scipy_seconds = time.perf_counter() - start
    got = sorted(zip(ev["t"].to_list(), ev["agent"].to_list()))
    want = sorted((t, a) for a, t in ref)
    first = min(len(got), len(want), 50)
    out: dict[str, Any] = {
        "followers": N,
        "t_end": t_end,
        "events_etsmc": len(got),
        "events_scipy": len(want),
        "first_50_same_followers": [a for _, a in got[:first]] == [a for _, a in want[:first]],
        "first_50_max_time_difference": max(abs(g[0] - w[0]) for g, w in zip(got[:first], want[:first])),
        "etsmc_seconds": best,
        "scipy_seconds": scipy_seconds,
        "speedup_over_scipy": scipy_seconds / best,
        "goal": "etsmc >= 100x faster than solve_ivp with events",
    }
    paper_t = 2.0 if quick else 10.0
    base = presets.sinha2017(dt=1e-4, t_end=paper_t).with_overrides(record="events")
    sampled = _timed(lambda: etsmc.simulate(base))
    out["paper"] = {"t_end": paper_t, "dt": 1e-4, "sampled_seconds": sampled}
    for method in ("dopri5", "rk4"):
        reg = base.with_overrides(events="located", on_zeno="regularize", method=method)
        start = time.perf_counter()
        result = etsmc.simulate(reg)
        out["paper"][f"located_{method}_seconds"] = time.perf_counter() - start
        out["paper"][f"located_{method}_events"] = result.events.height
    return out


def _timed(fn: Any) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start
