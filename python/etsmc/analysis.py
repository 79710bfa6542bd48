"""Event and trajectory statistics, and the Zeno / step-bound diagnosis (README,
Semantics; "Where we deviate from the paper, and why").

Every function returns a :class:`polars.DataFrame` with one row per follower
(``agent`` = 1..N; :func:`event_rate` one per follower and window), computed from the
frames of :class:`etsmc.Result` (README, Data).
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Any

import polars as pl

from etsmc.errors import ConfigError, config_error

if TYPE_CHECKING:
    from etsmc.scenario import Scenario

__all__ = [
    "event_rate",
    "events_per_step",
    "inter_event_stats",
    "savings_vs_periodic",
    "settling_time",
    "zeno_diagnosis",
]


def _frame(value: Any, name: str, columns: tuple[str, ...], what: str) -> pl.DataFrame:
    """``value`` if it is a polars DataFrame with ``columns``."""
    if not isinstance(value, pl.DataFrame):
        raise config_error(name, f"{name}: expected {what} (a polars DataFrame), got {type(value).__name__}")
    for column in columns:
        if column not in value.columns:
            raise config_error(name, f"{name}: no {column!r} column; expected {what}")
    return value


def _events(value: Any, *columns: str) -> pl.DataFrame:
    return _frame(value, "events", ("agent", *columns), "an events frame (Result.events)")


_MAX_STEPS = 2**62
"""The largest step count or window taken (``step`` is read as an i64)."""


def _integer(value: Any, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= value <= _MAX_STEPS:
        shown = f"{value!r:.60}" if not isinstance(value, int) or value.bit_length() <= 128 else "a huge integer"
        raise config_error(name, f"{name}: expected an integer from {low} to 2**62, got {shown}")
    return int(value)


def _number(value: Any, name: str, *, positive: bool = False) -> float:
    """A finite real number (``> 0`` when ``positive``; otherwise ``>= 0``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and type(value).__name__ != "bool_"
    try:
        x = float(value) if ok else math.nan
    except (OverflowError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and (x > 0 if positive else x >= 0)):
        bound = "> 0" if positive else ">= 0"
        raise config_error(name, f"{name}: expected a finite number {bound}, got {value!r:.60}")
    return x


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
    events = _events(events, "iet")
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
    steps = _integer(steps, "steps", 1)
    return _counts(_events(events)).select("agent", ((pl.col("events") - 1) / steps).alias("events_per_step"))


def savings_vs_periodic(events: pl.DataFrame, steps: int) -> pl.DataFrame:
    """Per follower: ``1 - events / (steps + 1)``, the fraction of control updates saved
    against updating at every grid time (``periodic(dt)``, counting the initial one).

    Examples
    --------
    >>> import polars as pl
    >>> savings_vs_periodic(pl.DataFrame({"agent": [1, 1, 2]}), steps=3).rows()
    [(1, 0.5), (2, 0.75)]
    """
    steps = _integer(steps, "steps", 0)
    return _counts(_events(events)).select("agent", (1 - pl.col("events") / (steps + 1)).alias("savings"))


def _counts(events: pl.DataFrame) -> pl.DataFrame:
    return events.group_by("agent").agg(pl.len().alias("events")).sort("agent")


def event_rate(events: pl.DataFrame, window_steps: int, *, dt: float, steps: int | None = None) -> pl.DataFrame:
    """Per follower and window of ``window_steps`` grid steps: the events in the window
    and their rate per unit time.

    The windows are ``[w, w + window_steps)`` in grid steps, ``w = 0, window_steps,
    2 window_steps, ...``, from step 0 to the window holding the last event (or step
    ``steps``, the run's last, when given); a window without events has a count of 0.
    The initial samples (``k = 0``, at step 0) are counted: filter ``k > 0`` first to
    leave them out. The last window is shorter than the others when the run ends inside
    it; its ``rate`` still divides by the full window.

    It is polars' ``group_by_dynamic`` on the integer ``step`` column (``t`` is a float,
    which ``group_by_dynamic`` does not take as an index; the frame's ``step`` is i32,
    or i64 for runs of 2^31 steps or more, because it takes no unsigned index either;
    it is read as i64 here), with the empty windows added::

        events.sort("agent", "step").group_by_dynamic(
            "step", every=f"{window_steps}i", group_by="agent"
        ).agg(pl.len().alias("events"))

    Parameters
    ----------
    events : polars.DataFrame
        An events frame (``Result.events``); ``agent`` and ``step`` are read.
    window_steps : int
        Window length in steps, ``>= 1``.
    dt : float
        The run's step (``Result.dt``), for ``t`` and ``rate``.
    steps : int, optional
        The run's number of steps (``Result.steps``): windows up to the last step, even
        without events there.

    Returns
    -------
    polars.DataFrame
        ``agent`` u32, ``step`` i64 (the window's first step), ``t`` (``step * dt``),
        ``events`` u32 and ``rate`` (``events / (window_steps * dt)``), sorted by agent
        and step.

    Examples
    --------
    >>> import polars as pl
    >>> ev = pl.DataFrame({"agent": [1, 2, 1, 1, 2], "step": [0, 0, 3, 4, 12]})
    >>> event_rate(ev, 5, dt=0.1).rows()  # doctest: +NORMALIZE_WHITESPACE
    [(1, 0, 0.0, 3, 6.0), (1, 5, 0.5, 0, 0.0), (1, 10, 1.0, 0, 0.0),
     (2, 0, 0.0, 1, 2.0), (2, 5, 0.5, 0, 0.0), (2, 10, 1.0, 1, 2.0)]
    """
    window_steps = _integer(window_steps, "window_steps", 1)
    dt = _number(dt, "dt", positive=True)
    steps = None if steps is None else _integer(steps, "steps", 0)
    events = _events(events, "step")
    frame = events.select(pl.col("agent").cast(pl.UInt32), pl.col("step").cast(pl.Int64)).sort("agent", "step")
    counts = frame.group_by_dynamic("step", every=f"{window_steps}i", group_by="agent").agg(
        pl.len().cast(pl.UInt32).alias("events")
    )
    last = max(frame["step"].max() or 0, steps or 0)  # type: ignore[operator]
    windows = pl.DataFrame({"step": pl.int_range(0, last + 1, window_steps, eager=True, dtype=pl.Int64)})
    full = (
        frame.select("agent").unique()
        .join(windows, how="cross")
        .join(counts, on=["agent", "step"], how="left")
        .with_columns(pl.col("events").fill_null(0))
    )  # fmt: skip
    return full.select(
        "agent",
        "step",
        (pl.col("step") * dt).alias("t"),
        "events",
        (pl.col("events") / (window_steps * dt)).alias("rate"),
    ).sort("agent", "step")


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
    trajectory = _frame(trajectory, "trajectory", ("t", "agent"), "a trajectory frame (Result.trajectory)")
    tol = _number(tol, "tol")
    ecols = ["e"] if "e" in trajectory.columns else sorted(c for c in trajectory.columns if c.startswith("e_"))
    if not ecols:
        raise config_error("trajectory", "trajectory: no 'e' (or 'e_0', ...) column; expected Result.trajectory")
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
    """Is the minimum inter-event time bound by the solver step? (README, "Where we
    deviate from the paper, and why")

    Runs ``scenario`` at its ``dt`` and at ``dt / 2`` (summaries only). If halving the
    step halves a follower's minimum inter-event time, the minimum is not a property
    of the trigger but of the grid: the rule fires at (almost) every step wherever it
    is tightest, and there is no positive lower bound to report -- in continuous
    time that is Zeno-like behaviour.

    Beside this step-halving verdict, the continuous-time one: the scenario run with
    located events (README, "Sampled or located events"; ``on_zeno = "regularize"``,
    and for a sampled scenario ``method = "rk4"`` on its own ``dt``), which finds each
    follower that is Zeno and when.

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
        an event, 1 = every step); ``zeno_located`` (the located run found the
        follower Zeno) and ``t_zeno_located`` (when it was first found so), both null
        for a swarm too large for located events.

    Examples
    --------
    >>> from etsmc import presets, Trigger
    >>> s = presets.sinha2017(dt=1e-3, t_end=1.0).with_overrides(trigger=Trigger.periodic(0.01))
    >>> zeno_diagnosis(s)["step_bound"].to_list()
    [False, False, False, False]
    >>> zeno_diagnosis(presets.sinha2017(dt=1e-3, t_end=0.5))["zeno_located"].to_list()
    [True, True, True, True]
    """
    from etsmc.result import simulate
    from etsmc.scenario import Scenario

    if not isinstance(scenario, Scenario):
        raise config_error("scenario", f"scenario: expected an etsmc.Scenario, got {type(scenario).__name__}")
    rtol = _number(rtol, "rtol")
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
        .join(_located_zeno(scenario), on="agent")
        .with_columns(ratio.alias("ratio"), (pl.col("iet_min") / scenario.dt).alias("iet_min_steps"))
        .with_columns(((pl.col("ratio") / 2 - 1).abs() <= rtol).fill_null(False).alias("step_bound"))
        .select(
            "agent", "iet_min", "iet_min_half", "ratio", "iet_min_steps", "step_bound",
            "events_per_step", "events_per_step_half", "zeno_located", "t_zeno_located",
        )  # fmt: skip
        .sort("agent")
    )


def _located_zeno(scenario: Scenario) -> pl.DataFrame:
    """Per follower: whether a located run (``on_zeno = "regularize"``) found it Zeno, and
    when (the event before its first one of reason ``zeno``); nulls for a scenario with
    more followers than located runs take."""
    from etsmc.result import simulate

    agents = pl.Series("agent", range(1, scenario.n + 1), dtype=pl.UInt32)
    changes: dict[str, Any] = {"events": "located", "on_zeno": "regularize", "record": "events"}
    if scenario.events != "located":
        changes["method"] = "rk4"
    try:
        located = scenario.with_overrides(changes)
    except ConfigError as err:
        if err.field != "simulation.events":
            raise
        return pl.DataFrame([agents, pl.Series("zeno_located", [None] * scenario.n, dtype=pl.Boolean),
                             pl.Series("t_zeno_located", [None] * scenario.n, dtype=pl.Float64)])  # fmt: skip
    events = simulate(located).events
    assert events is not None
    first = (
        events.filter(pl.col("reason") == "zeno")
        .group_by("agent")
        .agg((pl.col("t") - pl.col("iet")).min().alias("t_zeno_located"))
    )
    return (
        pl.DataFrame([agents])
        .join(first, on="agent", how="left")
        .with_columns(pl.col("t_zeno_located").is_not_null().alias("zeno_located"))
    )
