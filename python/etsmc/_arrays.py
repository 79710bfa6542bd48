"""Array-likes handed to the reader in the form it reads fastest (numpy columns, no
Python object per value), and nothing else: what the values may be, and every message
about them, is the reader's (it gets anything it would refuse as it was given)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _array(value: Any) -> np.ndarray | None:
    try:
        return np.asarray(value)
    except (TypeError, ValueError, OverflowError, UnicodeError):  # ragged, mixed
        return None


def index_column(value: Any) -> Any:
    """A 1-d integer array-like as a uint32 column when every value fits; otherwise
    ``value`` as it is."""
    a = _array(value)
    if a is not None and a.ndim == 1 and a.dtype.kind in "iu" and (not a.size or (a.min() >= 0 and a.max() < 2**32)):
        return a.astype(np.uint32)
    return value


def float_column(value: Any, m: int | None = None) -> Any:
    """A numeric array-like of at least one dimension as a float64 array, an (N, m)
    one flat (row-major); otherwise ``value`` as it is."""
    a = _array(value)
    if a is None or a.ndim == 0 or a.dtype.kind not in "iuf":
        return value
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim == 2 and m is not None and a.shape[1] == m:
        return a.reshape(-1)
    return a
