"""Plain-text tables: markdown for reports, and the same layout for the terminal."""

from __future__ import annotations

import math
from typing import Any

import polars as pl


def fmt(value: Any, digits: int = 4) -> str:
    """A cell: floats with ``digits`` significant digits, null/NaN as ``-``."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def markdown_table(frame: pl.DataFrame, *, digits: int = 4) -> str:
    """A markdown (pipe) table of ``frame``, columns padded to line up."""
    header = list(frame.columns)
    body = [[fmt(v, digits) for v in row] for row in frame.iter_rows()]
    widths = [max(len(h), *(len(r[k]) for r in body)) if body else len(h) for k, h in enumerate(header)]
    numeric = [dtype.is_numeric() for dtype in frame.dtypes]

    def line(cells: list[str]) -> str:
        padded = [c.rjust(w) if num else c.ljust(w) for c, w, num in zip(cells, widths, numeric, strict=True)]
        return "| " + " | ".join(padded) + " |"

    rule = "|" + "|".join(("-" * (w + 1) + ":") if num else ("-" * (w + 2)) for w, num in zip(widths, numeric, strict=True)) + "|"
    return "\n".join([line(header), rule, *(line(r) for r in body)])
