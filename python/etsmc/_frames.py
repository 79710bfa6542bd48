"""Polars frames of the run's outputs (README, Data), built from the compiled module's numpy columns.

The compiled ``Result`` (``etsmc._etsmc.Result``) owns each column as a read-only
numpy array made once from the Rust ``Vec`` (no copy: numpy takes over the buffer).
The frames here wrap those arrays; the float columns stay zero-copy, so a trajectory
frame costs no more memory than the run itself.

Schemas
-------
- trajectory: ``t`` f64, ``agent`` u32 (0 = leader), ``x``, ``e``, ``sigma``, ``u`` f64
  (``x_0, x_1, ...``, ``e_0, ...`` for m > 1); e, sigma and u are null on the
  leader's rows.
- events: ``agent`` u32, ``k`` u32 (0 = the initial sample), ``step`` i32 (the grid
  index of the event: ``t = step * dt``, exact), ``t`` f64, ``iet`` f64 (null at
  k = 0), ``iet_steps`` i32 (the inter-event time in steps, ``step`` minus the previous
  event's; null at k = 0), ``reason`` ``Enum(["init", "trigger", "heartbeat", "zeno"])`` (``zeno``: located runs only),
  ``s`` f64 (the Euclidean norm of the trigger signal at the event: ``|e_i|`` or
  ``|sigma_i|``), ``g`` f64 (the trigger function), ``u`` f64 (the new control;
  ``u_0, ...`` for m > 1). The core's ``k``, ``step`` and ``iet_steps`` are u32 (a run
  that keeps its log takes at most 2^32 - 2 steps; a longer one is refused); the frame
  holds ``step`` and ``iet_steps`` as i32 (the same buffer) for runs of fewer than
  2^31 steps and as i64 (a copy) for longer ones, because polars'
  ``group_by_dynamic`` takes an Int32/Int64 index, not an unsigned or float one (see
  :func:`etsmc.analysis.event_rate`). A sampled run's ``t`` and ``iet`` are not stored
  by the run: they are ``step * dt`` and ``step * dt - (step - iet_steps) * dt``,
  computed when the result is made, the same expressions and so the same bits as the
  run's own grid times (README, Data).
- summary: one row per follower: ``agent`` u32, ``events`` u64, ``events_per_step``,
  ``iet_min``, ``iet_median``, ``iet_max``, ``settling_time``, ``final_error``,
  ``rms_error``, ``rms_error_tail``, ``control_effort`` f64; a statistic that is not
  defined (fewer than two events, never settled) is null, and so is ``iet_median``
  when ``record = "summary"`` (the median needs every inter-event time, which a
  summary-only run does not keep: it stays O(N) in memory).

Nulls without copies
--------------------
The core's NaN (leader rows, ``iet`` at k = 0) becomes null by ``fill_nan(None)``: a
validity bitmap over the same numpy buffer (tests/test_binding.py checks the address).
``iet_steps`` 0 at k = 0 becomes null (a copy); the ``reason`` codes are the Enum's
physical values, read as the Enum over the same buffer (a copy on polars without
``Series.cat.to``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import polars as pl

if TYPE_CHECKING:
    from etsmc._etsmc import Result

__all__ = ["REASON", "events_frame", "summary_frame", "trajectory_frame"]

#: The dtype of the events' ``reason`` column; the categories in code order.
REASON = pl.Enum(["init", "trigger", "heartbeat", "zeno"])

#: Event-log columns that are u32 in the core and i32 (i64 for long runs) in the frame.
_STEPS = ("step", "iet_steps")

#: Runs of fewer steps than this hold ``step`` and ``iet_steps`` as i32.
_INT32_STEPS = 2**31

#: Trajectory quantities that are null on the leader's rows.
_FOLLOWER_ONLY = ("e", "sigma", "u")


def _series(name: str, values: np.ndarray, *, nullable: bool = False) -> pl.Series:
    s = pl.Series(name, values)
    return s.fill_nan(None) if nullable else s


def _is_follower_only(name: str) -> bool:
    return name.partition("_")[0] in _FOLLOWER_ONLY  # e, e_0, sigma_1, ...


def _reason(codes: pl.Series) -> pl.Series:
    """The u8 codes (0 init, 1 trigger, 2 heartbeat, 3 zeno) as :data:`REASON`."""
    to = getattr(codes.cat, "to", None)  # polars 2: the codes are the Enum's physical values
    if to is not None:
        return to(REASON)
    return codes.replace_strict([0, 1, 2, 3], REASON.categories, return_dtype=REASON)


def trajectory_frame(raw: Result) -> pl.DataFrame | None:
    """The trajectory in long form, or None when it was not recorded."""
    cols = raw.trajectory_columns()
    if cols is None:
        return None
    return pl.DataFrame(
        [_series(name, arr, nullable=_is_follower_only(name)) for name, arr in cols.items()]
    )


def events_frame(raw: Result) -> pl.DataFrame | None:
    """The event log, or None when it was not recorded."""
    cols = raw.events_columns()
    if cols is None:
        return None
    narrow = raw.steps < _INT32_STEPS  # every step and iet_steps is at most raw.steps
    series = []
    for name, arr in cols.items():
        if name == "reason":
            series.append(_reason(pl.Series(name, arr)))
        elif name in _STEPS:
            # u32 below 2^31: the same buffer as i32; a longer run's widened to i64.
            s = pl.Series(name, arr.view(np.int32)) if narrow else pl.Series(name, arr).cast(pl.Int64)
            series.append(s.replace(0, None) if name == "iet_steps" else s)
        else:
            series.append(_series(name, arr, nullable=name == "iet"))
    return pl.DataFrame(series)


def summary_frame(raw: Result) -> pl.DataFrame:
    """The per-follower summary; undefined statistics are null."""
    cols = raw.summary_columns()
    if raw.zeno is not None:
        # A located run that stopped at a Zeno follower: its accumulation time, null
        # for the others.
        agent, _, t_zeno = raw.zeno
        cols["t_zeno"] = np.where(cols["agent"] == agent, t_zeno, np.nan)
    return pl.DataFrame(
        [_series(name, arr, nullable=arr.dtype.kind == "f") for name, arr in cols.items()]
    )
