"""The paper's example under continuous control against a plain NumPy RK4 loop.

The loop is written from README, Semantics only: t_k = k dt; at every t_k every follower
samples (``periodic(dt)``) and computes its control from the current states; the
control is held over the step; classical RK4 on leader and followers together, with
the disturbances evaluated at the stage times.
"""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import Controller, Trigger, presets

DT, T_END = 1e-3, 2.0
K, TAU = 15.0, 0.5

A = np.array([[0, 0, 1, 0], [0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
H = np.diag(A.sum(axis=1)) - A + np.diag([1.0, 1.0, 0.0, 0.0])
H_INV = np.linalg.inv(H)
X0 = np.array([0.0, 10.0, -7.0, 4.0, -9.0])  # leader first


def leader_velocity(t: float, x0: float) -> float:
    u0 = 2 * np.cos(0.1 * np.pi * t) / (1 + np.exp(-t))
    return u0 * np.cos(t) + 0.2 * np.sin(x0)


def drift(t: float, x: np.ndarray) -> np.ndarray:
    x1, x2, x3, x4 = x
    return np.array(
        [
            0.1 * np.cbrt(np.sin(x1)) + np.cos(2 * np.pi * t) ** 2 + np.exp(-t),
            0.1 * np.sin(x2) + np.cos(2 * np.pi * t),
            -x3 * np.cos(t) - np.sin(x3) - np.cos(x3),
            np.sin(x4) + np.cos(np.exp(-x4 * t)),
        ]
    )


def reaching(s: np.ndarray) -> np.ndarray:
    return K * np.abs(s) ** TAU * np.sign(s)


def control(law: str, t: float, x: np.ndarray) -> np.ndarray:
    x0, xf = x[0], x[1:]
    sigma = H @ (xf - x0)
    f, v0 = drift(t, xf), leader_velocity(t, x0)
    if law == "cancel":
        return -f + v0 - H_INV @ reaching(sigma)
    return -H_INV @ (reaching(sigma) + f - v0)  # "paper", eq. (13) as printed


def reference(law: str, amplitude: float) -> np.ndarray:
    """States at every grid time, shape (steps + 1, 5)."""
    steps = round(T_END / DT)

    def rhs(t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        d = amplitude * np.sin(np.pi**2 * t**2)
        return np.concatenate([[leader_velocity(t, x[0])], drift(t, x[1:]) + u + d])

    out = np.empty((steps + 1, 5))
    x = X0.copy()
    out[0] = x
    for k in range(steps):
        t = k * DT
        u = control(law, t, x)
        k1 = rhs(t, x, u)
        k2 = rhs(t + DT / 2, x + DT / 2 * k1, u)
        k3 = rhs(t + DT / 2, x + DT / 2 * k2, u)
        k4 = rhs(t + DT, x + DT * k3, u)
        x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = x
    return out


@pytest.mark.parametrize("law", ["cancel", "paper"])
@pytest.mark.parametrize(("case", "amplitude"), [("nominal", 0.0), ("matched", 0.3)])
def test_matches_numpy_rk4(law: str, case: str, amplitude: float) -> None:
    scenario = presets.sinha2017(case, dt=DT, t_end=T_END).with_overrides(
        trigger=Trigger.periodic(DT), controller=Controller(law=law, K=K, tau=TAU)
    )
    result = etsmc.simulate(scenario)
    traj = result.trajectory.sort("t", "agent")
    expected = reference(law, amplitude)
    steps = expected.shape[0] - 1
    assert result.steps == steps
    t = traj.filter(pl.col("agent") == 0)["t"].to_numpy()
    np.testing.assert_array_equal(t, np.arange(steps + 1) * DT)
    x = traj["x"].to_numpy().reshape(steps + 1, 5)
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-9)
    # continuous control: one event per follower at every grid time
    assert result.events.group_by("agent").len()["len"].to_list() == [steps + 1] * 4


def test_recording_every_n_steps_picks_the_same_samples() -> None:
    scenario = presets.sinha2017(dt=DT, t_end=T_END).with_overrides(trigger=Trigger.periodic(DT))
    full = etsmc.simulate(scenario).trajectory
    every = etsmc.simulate(scenario, record_every=7).trajectory
    steps = round(T_END / DT)
    assert every["t"].unique().len() == steps // 7 + 1
    picked = full.join(every.select("t", "agent"), on=["t", "agent"], how="semi").sort("t", "agent")
    assert picked.equals(every.sort("t", "agent"), null_equal=True)
