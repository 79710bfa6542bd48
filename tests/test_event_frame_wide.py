"""The events frame of a run of 2^31 steps or more: ``step`` and ``iet_steps`` as Int64
(the u32 values above 2^31 - 1 kept, not read as negative i32), ``iet_steps`` 0 as null,
as for a shorter run's Int32 (README, Data). A stand-in for the compiled result holds
the columns such a run would hand over; running 2^31 steps is out of a test's reach."""

from __future__ import annotations

import numpy as np
import polars as pl

from etsmc import _frames


class _Raw:
    def __init__(self, steps: int) -> None:
        self.steps = steps

    def events_columns(self) -> dict[str, np.ndarray]:
        big = 2**32 - 3  # above i32's range
        return {
            "agent": np.array([1, 1, 2], dtype=np.uint32),
            "k": np.array([0, 1, 0], dtype=np.uint32),
            "step": np.array([0, big, 5], dtype=np.uint32),
            "t": np.array([0.0, big * 1e-9, 5e-9]),
            "iet": np.array([np.nan, big * 1e-9, np.nan]),
            "iet_steps": np.array([0, big, 0], dtype=np.uint32),
            "reason": np.array([0, 1, 0], dtype=np.uint8),
            "s": np.zeros(3),
            "g": np.zeros(3),
            "u": np.ones(3),
        }


def test_a_long_run_gets_int64_steps_with_their_values() -> None:
    frame = _frames.events_frame(_Raw(2**32 - 2))
    assert frame is not None
    assert frame.schema["step"] == pl.Int64 and frame.schema["iet_steps"] == pl.Int64
    assert frame["step"].to_list() == [0, 2**32 - 3, 5]
    assert frame["iet_steps"].to_list() == [None, 2**32 - 3, None]
    assert frame["iet"].to_list()[0] is None


def test_a_short_run_gets_int32_steps() -> None:
    raw = _Raw(2**31 - 1)
    cols = raw.events_columns()
    cols["step"][1] = cols["iet_steps"][1] = 7
    raw.events_columns = lambda: cols  # type: ignore[method-assign]
    frame = _frames.events_frame(raw)
    assert frame is not None
    assert frame.schema["step"] == pl.Int32 and frame.schema["iet_steps"] == pl.Int32
    assert frame["step"].to_list() == [0, 7, 5]
    assert frame["iet_steps"].to_list() == [None, 7, None]
