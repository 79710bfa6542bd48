"""Event and trajectory statistics, and the Zeno / step-bound diagnosis of SPEC section 4.

Every function returns a :class:`polars.DataFrame` with one row per follower
(``agent`` = 1..N), computed from the frames of SPEC section 7.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import polars as pl

if TYPE_CHECKING:
    from etsmc.scenario import Scenario

__all__ = [
    "events_per_step",
    "inter_event_stats",
    "savings_vs_periodic",
    "settling_time",
    "zeno_diagnosis",
]


def inter_event_stats(events: pl.DataFrame) -> pl.DataFrame:
    """Per follower: the number of events and min, median, mean, max inter-event time.

    Parameters
    ----------
    events : polars.DataFrame
        An events frame (``Result.events``).

    Returns
    -------
    polars.DataFrame
        ``agent, events, iet_min, iet_median, iet_mean, iet_max`` (the event count
        includes the initial sample; the iet columns are null for a follower with
        no event after it).

    Examples
    --------
    >>> import polars as pl
    >>> ev = pl.DataFrame({"agent": [1, 1, 1, 2], "iet": [None, 0.1, 0.3, None]})
    >>> inter_event_stats(ev).select("agent", "events", "iet_min", "iet_mean").rows()
    [(1, 3, 0.1, 0.2), (2, 1, None, None)]
    """
    iet = pl.col("iet")
    return (
        events.group_by("agent")
        .agg(
            pl.len().cast(pl.Int64).alias("events"),
            iet.min().alias("iet_min"),
            iet.median().alias("iet_median"),
            iet.mean().alias("iet_mean"),
            iet.max().alias("iet_max"),
        )
        .sort("agent")
    )


def events_per_step(events: pl.DataFrame, steps: int) -> pl.DataFrame:
    """Per follower: events after the initial sample divided by the number of steps.

    1.0 means the trigger fired at every solver step, i.e. continuous control; it is
    the ``events_per_step`` of the summary.

    Examples
    --------
    >>> import polars as pl
    >>> events_per_step(pl.DataFrame({"agent": [1, 1, 1]}), steps=4).rows()
    [(1, 0.5)]
    """
    return _counts(events).select("agent", ((pl.col("events") - 1) / steps).alias("events_per_step"))


def savings_vs_periodic(events: pl.DataFrame, steps: int) -> pl.DataFrame:
    """Per follower: ``1 - events / (steps + 1)``, the fraction of control updates saved
    against updating at every grid time (``periodic(dt)``, counting the initial one).

    Examples
    --------
    >>> import polars as pl
    >>> savings_vs_periodic(pl.DataFrame({"agent": [1, 1, 2]}), steps=3).rows()
    [(1, 0.5), (2, 0.75)]
    """
    return _counts(events).select("agent", (1 - pl.col("events") / (steps + 1)).alias("savings"))


def _counts(events: pl.DataFrame) -> pl.DataFrame:
    return events.group_by("agent").agg(pl.len().alias("events")).sort("agent")


def settling_time(trajectory: pl.DataFrame, tol: float) -> pl.DataFrame:
    """Per follower: the first recorded time after which ``|e_i| <= tol`` for good.

    For m > 1, ``|e_i|`` is the Euclidean norm of ``e_0, e_1, ...``. Null when the
    error is above ``tol`` at the last recorded time.

    Examples
    --------
    >>> import polars as pl
    >>> traj = pl.DataFrame({
    ...     "t": [0.0, 0.0, 1.0, 1.0, 2.0, 2.0], "agent": [0, 1] * 3,
    ...     "e": [None, 3.0, None, 0.0, None, 0.005],
    ... })
    >>> settling_time(traj, 0.01).rows()
    [(1, 1.0)]
    """
    ecols = ["e"] if "e" in trajectory.columns else sorted(c for c in trajectory.columns if c.startswith("e_"))
    norm = pl.sum_horizontal([pl.col(c) ** 2 for c in ecols]).sqrt()
    return (
        trajectory.filter(pl.col("agent") > 0)
        .sort("agent", "t")
        .with_columns(norm.alias("err"))
        .with_columns(pl.col("err").reverse().cum_max().reverse().over("agent").alias("worst_after"))
        .group_by("agent", maintain_order=True)
        .agg(pl.col("t").filter(pl.col("worst_after") <= tol).min().alias("settling_time"))
    )


def zeno_diagnosis(scenario: Scenario, *, rtol: float = 0.05) -> pl.DataFrame:
    """Is the minimum inter-event time bound by the solver step? (SPEC section 4)

    Runs ``scenario`` at its ``dt`` and at ``dt / 2`` (summaries only). If halving the
    step halves a follower's minimum inter-event time, the minimum is not a property
    of the trigger but of the grid: the rule fires at (almost) every step wherever it
    is tightest, and there is no positive lower bound to report -- in continuous
    time that is Zeno-like behaviour.

    Parameters
    ----------
    scenario : Scenario
    rtol : float
        ``step_bound`` is ``|ratio / 2 - 1| <= rtol``.

    Returns
    -------
    polars.DataFrame
        ``agent``; ``iet_min`` and ``iet_min_half`` (at dt and dt/2); ``ratio``
        (their quotient, 2 when step bound, about 1 when the trigger has its own
        minimum); ``iet_min_steps`` (``iet_min / dt``); ``step_bound``;
        ``events_per_step`` and ``events_per_step_half`` (the fraction of steps with
        an event, 1 = every step).

    Examples
    --------
    >>> from etsmc import presets, Trigger
    >>> s = presets.sinha2017(dt=1e-3, t_end=1.0).with_overrides(trigger=Trigger.periodic(0.01))
    >>> zeno_diagnosis(s)["step_bound"].to_list()
    [False, False, False, False]
    """
    from etsmc.result import simulate

    coarse = simulate(scenario, record="summary").summary()
    fine = simulate(scenario.with_overrides(dt=scenario.dt / 2), record="summary").summary()

    def pick(summary: pl.DataFrame, suffix: str) -> pl.DataFrame:
        return summary.select(
            "agent",
            pl.col("iet_min").fill_nan(None).alias(f"iet_min{suffix}"),
            pl.col("events_per_step").alias(f"events_per_step{suffix}"),
        )

    ratio = pl.col("iet_min") / pl.col("iet_min_half")
    return (
        pick(coarse, "")
        .join(pick(fine, "_half"), on="agent")
        .with_columns(ratio.alias("ratio"), (pl.col("iet_min") / scenario.dt).alias("iet_min_steps"))
        .with_columns(((pl.col("ratio") / 2 - 1).abs() <= rtol).fill_null(False).alias("step_bound"))
        .select(
            "agent", "iet_min", "iet_min_half", "ratio", "iet_min_steps", "step_bound",
            "events_per_step", "events_per_step_half",
        )  # fmt: skip
        .sort("agent")
    )
