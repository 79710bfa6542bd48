"""Ready scenarios: the paper's example (Sinha & Mishra 2017, section V; what we changed:
README, "Where we deviate from the paper, and why") with all its cases."""

from __future__ import annotations

from etsmc._etsmc import PAPER
from etsmc.errors import config_error
from etsmc.graph import Graph
from etsmc.scenario import Controller, Follower, Leader, Scenario, Trigger

__all__ = ["CASES", "sinha2017"]

CASES: tuple[str, ...] = (
    "nominal",
    "matched",
    "mismatched",
    "formation",
    "formation_matched",
    "formation_mismatched",
)
"""The cases of the paper's section V, in its order."""

_DYNAMICS = (
    "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
    "0.1*sin(x) + cos(2*pi*t)",
    "-x*cos(t) - sin(x) - cos(x)",
    "sin(x) + cos(exp(-x*t))",
)
#: The paper's trigger parameters (eq. 27).
_PAPER_RULE = {key: PAPER[key] for key in ("g1", "g2", "c0", "c1", "beta")}
_FORMATION = tuple(PAPER["formation"])  # ours: the paper gives no values
_AMPLITUDE = {"nominal": None, "matched": PAPER["amplitude_matched"], "mismatched": PAPER["amplitude_mismatched"]}


def sinha2017(case: str = "nominal", *, dt: float = PAPER["dt"], t_end: float = PAPER["t_end"]) -> Scenario:
    """The example of Sinha & Mishra (2017), section V.

    One leader, four heterogeneous scalar followers, the graph of the paper's fig. 1,
    law ``paper`` (eq. 13 as printed) with ``K = 15, tau = 0.5``, and the trigger of
    eq. (27) on the tracking error with ``g1 = g2 = 0.8, c0 = 1e-4, c1 = 0.2499,
    beta = 1``. Note that ``beta = 1`` is not in ``(0, lambda_2(L)) = (0, 1)`` as the
    paper requires: :meth:`Scenario.check` warns.

    Parameters
    ----------
    case : str
        One of :data:`CASES`: ``nominal``; ``matched`` (``d_i = 0.3 sin(pi^2 t^2)``
        on every follower); ``mismatched`` (amplitude 9: in a scalar fully actuated
        system every disturbance is matched, the paper's "mismatched" case is the
        large one); ``formation`` (offsets ``alpha = (2, 4, -2, -4)``, ours) and
        ``formation_matched`` / ``formation_mismatched``.
    dt, t_end : float
        Step and final time.

    Returns
    -------
    Scenario

    Examples
    --------
    >>> s = sinha2017("formation_matched", dt=1e-3)
    >>> [f.offset[0] for f in s.followers]
    [2.0, 4.0, -2.0, -4.0]
    >>> s.followers[0].disturbance
    ('0.3*sin(pi^2*t^2)',)
    """
    if case not in CASES:
        raise config_error("case", f"case: unknown case {case!r}; expected one of {list(CASES)}")
    formation = case.startswith("formation")
    amplitude = _AMPLITUDE[case.removeprefix("formation").strip("_") or "nominal"]
    disturbance = "0" if amplitude is None else f"{amplitude:g}*sin(pi^2*t^2)"
    offsets = _FORMATION if formation else (0.0,) * 4
    return Scenario(
        definitions={"u0": "2*cos(0.1*pi*t)/(1 + exp(-t))"},
        leader=Leader(dynamics="u0*cos(t) + 0.2*sin(x)", x0=PAPER["x0"][0]),
        followers=tuple(
            Follower(dynamics=f, x0=x0, offset=a, disturbance=disturbance)
            for f, x0, a in zip(_DYNAMICS, PAPER["x0"][1:], offsets, strict=True)
        ),
        graph=Graph.from_adjacency(PAPER["adjacency"], pinning=PAPER["pinning"]),
        controller=Controller(law="paper", K=PAPER["K"], tau=PAPER["tau"]),
        trigger=Trigger.sinha2017(**_PAPER_RULE, signal="tracking", mode="level"),
        t_end=t_end,
        dt=dt,
    )
