"""Located events (README, "Sampled or located events") against independent references:
a closed form, and SciPy's solve_ivp with event functions restarted at every event."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest
from scipy.integrate import solve_ivp

import etsmc
from etsmc import Scenario, presets

A_FOLLOWER = 1.5


def scalar(trigger: dict, *, dt: float = 1e-2, t_end: float = 4.0, **sim) -> Scenario:
    """x' = -a x + u, pinned, a constant leader at 0.5, law cancel (H = 1)."""
    return Scenario.from_dict(
        {
            "simulation": {"t_end": t_end, "dt": dt, "events": "located", **sim},
            "graph": {"adjacency": [[0.0]], "pinning": [1.0]},
            "leader": {"dynamics": "0", "x0": 0.5},
            "followers": [{"dynamics": f"-{A_FOLLOWER}*x", "x0": 3.0}],
            "controller": {"law": "cancel", "K": 2.0, "tau": 0.5},
            "trigger": trigger,
        }
    )


def closed_form(c: float, t_end: float) -> list[float]:
    """Event times of `scalar` with a static gap trigger c: between events x(t) = u/a +
    (x_k - u/a) e^{-a (t - t_k)}, so the gap reaches c after tau = -ln(1 - c/|u/a - x_k|)/a;
    u = a x_k - K sqrt|e_k| sign(e_k) (law cancel)."""
    a, t, x, times = A_FOLLOWER, 0.0, 3.0, [0.0]
    while True:
        e = x - 0.5
        u = a * x - 2.0 * math.sqrt(abs(e)) * math.copysign(1.0, e)
        span = abs(u / a - x)
        if c >= span:
            return times
        tau = -math.log(1.0 - c / span) / a
        if t + tau > t_end:
            return times
        t += tau
        x = u / a + (x - u / a) * math.exp(-a * tau)
        times.append(t)


TIGHT = {"rtol": 1e-12, "atol": 1e-13, "event_tol": 1e-12}


def test_closed_form_event_times_within_1e9():
    want = closed_form(0.05, 4.0)
    ev = etsmc.simulate(scalar({"rule": "static", "c0": 0.05, "mode": "gap"}, **TIGHT)).events
    got = ev["t"].to_numpy()
    assert len(got) == len(want) > 20
    assert np.max(np.abs(got - np.array(want))) < 1e-9


def test_the_recording_grid_does_not_move_the_events():
    trig = {"rule": "static", "c0": 0.05, "mode": "gap"}
    coarse = etsmc.simulate(scalar(trig, dt=1e-2, zeno_dwell=1e-3, **TIGHT)).events["t"].to_numpy()
    fine = etsmc.simulate(scalar(trig, dt=1e-3, zeno_dwell=1e-3, **TIGHT)).events["t"].to_numpy()
    assert len(coarse) == len(fine)
    assert np.max(np.abs(coarse - fine)) < 1e-9


# -- against solve_ivp -------------------------------------------------------------------

# Two followers, both pinned, follower 2 hears follower 1; leader v0 = cos(t).
F = [lambda t, x: -x, lambda t, x: -0.5 * x + math.sin(t)]
F_SRC = ["-x", "-0.5*x + sin(t)"]
ADJ = np.array([[0.0, 0.0], [1.0, 0.0]])
PIN = np.array([1.0, 1.0])
H = np.diag(ADJ.sum(1)) - ADJ + np.diag(PIN)
K, TAU = 2.0, 0.5
X0 = [0.0, 2.0, -1.5]


def r(s):
    return K * np.abs(s) ** TAU * np.sign(s)


class Reference:
    """The closed loop with SciPy: DOP853 at rtol = atol = 1e-12, one terminal event
    function per follower, restarted at every event with the updates of the README."""

    def __init__(self, law: str, trig: dict, t_end: float):
        self.law, self.trig, self.t_end = law, trig, t_end
        self.u = np.zeros(2)
        self.s_ref = np.zeros(2)
        self.t_last = np.zeros(2)
        self.bx = np.array(X0[1:])  # broadcasts (local): state and velocity
        self.bv = np.zeros(2)

    def rates(self, t, z):
        x = z[:3]
        f = np.array([math.cos(t), F[0](t, x[1]), F[1](t, x[2])])
        return f, f + np.concatenate([[0.0], self.u])

    def signals(self, t, z):
        _, xdot = self.rates(t, z)
        return z[1:3] - z[0], xdot[1:3] - xdot[0]

    def g(self, i, t, z):
        s, sd = self.signals(t, z)
        p, eps = self.trig, self.s_ref[i] - s[i]
        rule = p["rule"]
        if rule == "static":
            return abs(eps) - p["c0"]
        if rule == "relative":
            return abs(eps) - (p["delta"] * abs(s[i]) + p["c0"])
        if rule == "decaying":
            return abs(eps) - (p["c0"] + p["c1"] * math.exp(-p["beta"] * t))
        if rule == "sinha2017":
            thr = p["c0"] + p["c1"] * math.exp(-p["beta"] * t)
            return abs(p["g1"] * eps + p["g2"] * sd[i] ** 2) - thr
        if rule == "dynamic":
            w = p["delta"] * abs(s[i]) - abs(eps)
            return -p["theta"] * w - z[3 + i]
        raise AssertionError(rule)

    def rhs(self, t, z):
        _, xdot = self.rates(t, z)
        deta = np.zeros(2)
        if self.trig["rule"] == "dynamic":
            s, _ = self.signals(t, z)
            w = self.trig["delta"] * np.abs(s) - np.abs(self.s_ref - s)
            deta = -self.trig["lambda"] * z[3:] + w
        return np.concatenate([xdot, deta])

    def update(self, fired, t, z):
        f, xdot = self.rates(t, z)
        x = z[:3]
        if self.law == "local":
            new_bx, new_bv = self.bx.copy(), self.bv.copy()
            for i in np.flatnonzero(fired):
                ref_x = ADJ[i] @ self.bx + PIN[i] * x[0]
                ref_v = ADJ[i] @ self.bv + PIN[i] * f[0]
                w = ADJ[i].sum() + PIN[i]
                sigma = w * x[1 + i] - ref_x
                self.u[i] = -f[1 + i] + (ref_v - r(sigma)) / w
                new_bx[i], new_bv[i] = x[1 + i], f[1 + i] + self.u[i]
            self.bx, self.bv = new_bx, new_bv
            return
        sigma = H @ (x[1:] - x[0])
        if self.law == "paper":
            u = -np.linalg.solve(H, r(sigma) + f[1:] - f[0])
        else:
            u = -f[1:] + f[0] - np.linalg.solve(H, r(sigma))
        self.u[fired] = u[fired]

    def instant(self, t, z, first: int | None):
        done = np.zeros(2, bool)
        while True:
            fired = np.array(
                [not done[i] and (i == first or self.g(i, t, z) >= 0.0) for i in range(2)]
            )
            first = None
            if not fired.any():
                break
            self.update(fired, t, z)
            done |= fired
        s, _ = self.signals(t, z)
        self.s_ref[done] = s[done]
        self.t_last[done] = t
        return [(i + 1, t) for i in np.flatnonzero(done)]

    def run(self):
        z = np.array(X0 + [self.trig.get("eta0", 0.0)] * 2)
        self.update(np.array([True, True]), 0.0, z)
        self.s_ref, _ = self.signals(0.0, z)
        events, t = [(1, 0.0), (2, 0.0)], 0.0
        while t < self.t_end:
            fns = []
            for i in range(2):
                fn = lambda tt, zz, i=i: self.g(i, tt, zz)  # noqa: E731
                fn.terminal, fn.direction = True, 1
                fns.append(fn)
            sol = solve_ivp(self.rhs, (t, self.t_end), z, method="DOP853",
                            rtol=1e-12, atol=1e-12, events=fns)
            hits = [(te[0], i) for i, te in enumerate(sol.t_events) if len(te)]
            if not hits:
                break
            t, first = min(hits)
            z = sol.y_events[first][0]
            events += self.instant(t, z, first)
        return events


def pair(law: str, trig: dict, t_end: float) -> Scenario:
    return Scenario.from_dict(
        {
            "simulation": {"t_end": t_end, "dt": 1e-2, "events": "located", **TIGHT},
            "graph": {"adjacency": ADJ.tolist(), "pinning": PIN.tolist()},
            "leader": {"dynamics": "cos(t)", "x0": X0[0]},
            "followers": [{"dynamics": F_SRC[i], "x0": X0[1 + i]} for i in range(2)],
            "controller": {"law": law, "K": K, "tau": TAU},
            "trigger": trig,
        }
    )


RULES = [
    {"rule": "static", "c0": 0.1, "mode": "gap"},
    {"rule": "relative", "delta": 0.2, "c0": 0.05},
    {"rule": "decaying", "c0": 0.05, "c1": 0.3, "beta": 1.0},
    {"rule": "dynamic", "delta": 0.3, "lambda": 2.0, "theta": 1.0, "eta0": 0.2},
    {"rule": "sinha2017", "g1": 0.8, "g2": 0.01, "c0": 0.05, "c1": 0.2, "beta": 1.0, "mode": "gap"},
]


@pytest.mark.parametrize("law", ["cancel", "paper", "local"])
@pytest.mark.parametrize("trig", RULES, ids=[r["rule"] for r in RULES])
def test_against_solve_ivp_with_events(law, trig):
    t_end = 3.0
    want = Reference(law, trig, t_end).run()
    ev = etsmc.simulate(pair(law, trig, t_end)).events.sort(["t", "agent"])
    got = list(zip(ev["agent"].to_list(), ev["t"].to_list()))
    # Event counts, and the first events (follower and time).
    assert abs(len(got) - len(want)) <= 1, (len(got), len(want))
    assert len(want) >= 6
    for (ga, gt), (wa, wt) in zip(got[:12], sorted(want, key=lambda e: (e[1], e[0]))[:12]):
        assert ga == wa and abs(gt - wt) < 1e-7, (ga, gt, wa, wt)


# -- Zeno, interval rules, determinism -------------------------------------------------


def test_the_papers_rule_raises_zeno_error_naming_the_follower():
    paper = presets.sinha2017().with_overrides(events="located", t_end=1.0)
    with pytest.raises(etsmc.ZenoError) as info:
        etsmc.simulate(paper)
    err = info.value
    assert isinstance(err, etsmc.SimulationError)
    assert (err.agent, err.t, err.t_zeno) == (1, 0.0, 0.0)
    assert 'on_zeno = "regularize"' in str(err) and "min_interval" in str(err)
    assert etsmc.Result(err.partial, paper).events.height == 4
    stopped = etsmc.simulate(paper.with_overrides(on_zeno="stop"))
    assert stopped.zeno == (1, 0.0, 0.0)
    assert stopped.summary()["t_zeno"].to_list() == [0.0, None, None, None]
    reg = etsmc.simulate(paper.with_overrides(on_zeno="regularize", zeno_dwell=1e-3))
    ev = reg.events
    assert reg.zeno is None
    assert set(ev.filter(ev["reason"] == "zeno")["agent"].to_list()) <= {1, 2, 3, 4}
    assert ev.filter(ev["k"] > 0)["iet"].min() >= 1e-3 - 1e-12


def test_periodic_dwell_and_heartbeat_at_their_exact_instants():
    ev = etsmc.simulate(scalar({"rule": "periodic", "h": 0.3}, t_end=3.0)).events
    assert np.max(np.abs(ev["t"].to_numpy() - 0.3 * np.arange(ev.height))) < 1e-12
    beat = {"rule": "static", "c0": 100.0, "mode": "gap", "max_interval": 0.7}
    ev = etsmc.simulate(scalar(beat, t_end=3.0)).events
    assert ev["reason"].to_list()[1:] == ["heartbeat"] * 4
    assert np.max(np.abs(ev["t"].to_numpy() - 0.7 * np.arange(5))) < 1e-12
    dwell = {"rule": "static", "c0": 0.05, "mode": "gap", "min_interval": 0.25}
    ev = etsmc.simulate(scalar(dwell, t_end=1.0)).events
    assert np.max(np.abs(ev["t"].to_numpy()[:4] - 0.25 * np.arange(4))) < 1e-12


def test_bit_identical_events_for_repeated_runs_and_any_thread_count():
    sc = pair("local", RULES[3], 3.0)
    first = etsmc.simulate(sc).events
    for threads in (1, 2, 4):
        assert etsmc.simulate(sc, threads=threads).events.equals(first)


def test_located_keys_are_checked():
    with pytest.raises(etsmc.ConfigError) as info:
        scalar({"rule": "periodic", "h": 0.3}, rtol=-1.0)
    assert info.value.field == "simulation.rtol" and "-1" in str(info.value)
    with pytest.raises(etsmc.ConfigError) as info:
        scalar({"rule": "periodic", "h": 0.3}, on_zeno="ignore")
    assert info.value.field == "simulation.on_zeno"
    with pytest.raises(etsmc.ConfigError) as info:
        presets.sinha2017().with_overrides(rtol=1e-6)
    assert info.value.field == "simulation.rtol" and "located" in str(info.value)
    with pytest.raises(etsmc.ConfigError) as info:
        presets.sinha2017().with_overrides(method="dopri5")
    assert info.value.field == "simulation.method"


def test_a_large_swarm_located_is_a_config_error_naming_the_limit():
    n = 300
    swarm = Scenario.from_dict(
        {
            "simulation": {"t_end": 1.0, "dt": 1e-2},
            "graph": {"edges": [[i + 2, i + 1, 1.0] for i in range(n - 1)], "pinning": [1.0] * n},
            "leader": {"dynamics": "0", "x0": 0.0},
            "followers": [{"dynamics": "0", "x0": 1.0}] * n,
            "controller": {"law": "local", "K": 1.0, "tau": 0.5},
            "trigger": {"rule": "periodic", "h": 0.1},
        }
    )
    with pytest.raises(etsmc.ConfigError) as info:
        swarm.with_overrides(events="located")
    assert info.value.field == "simulation.events"
    assert "256" in str(info.value) and "sampled" in str(info.value)


def test_a_zeno_run_of_a_sweep_is_an_error_row_and_the_others_are_kept():
    paper = presets.sinha2017(dt=1e-3, t_end=0.5).with_overrides(events="located", method="rk4")
    frame = etsmc.sweep(paper, [{"on_zeno": "error"}, {"on_zeno": "regularize"}, {"events": "sampled", "method": "rk4"}])
    errors = frame["error"].to_list()
    assert errors[0] is not None and "follower 1 is Zeno" in errors[0]
    assert errors[1] is None and errors[2] is None


def test_cli_run_with_located_events(tmp_path, capsys):
    import json

    from etsmc.cli import main

    scenario = tmp_path / "paper.toml"
    presets.sinha2017(dt=1e-3, t_end=0.5).to_toml(scenario)
    out = tmp_path / "stopped"
    assert main(["run", str(scenario), "--out", str(out), "--events", "located", "--on-zeno", "stop"]) == 0
    summary = pl.read_parquet(out / "summary.parquet")
    assert summary["t_zeno"].to_list() == [0.0, None, None, None]
    assert 'events = "located"' in (out / "scenario.toml").read_text()
    # on_zeno = "error": the partial run is written and the error reported (exit 2).
    failed = tmp_path / "failed"
    assert main(["run", str(scenario), "--out", str(failed), "--events", "located"]) == 2
    status = json.loads((failed / "status.json").read_text())
    assert status["partial"] and "Zeno" in status["error"]
    capsys.readouterr()


def test_a_located_scenario_round_trips_through_its_file(tmp_path):
    import dataclasses

    base = presets.sinha2017(dt=1e-3, t_end=1.0)
    loc = dataclasses.replace(base, events="located", on_zeno="stop")
    assert (loc.method, loc.rtol, loc.zeno_count, loc.zeno_dwell) == ("dopri5", 1e-8, 50, None)
    assert Scenario.from_dict(loc.to_dict()) == loc
    path = tmp_path / "located.toml"
    loc.to_toml(path)
    assert Scenario.from_toml(path) == loc
    # zeno_dwell left at its default follows dt.
    assert etsmc.simulate(loc.with_overrides(dt=2e-3, on_zeno="regularize", method="rk4")).events.filter(
        pl.col("reason") == "zeno"
    )["iet"].min() >= 2e-3 - 1e-12
