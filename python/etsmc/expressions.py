"""The expression language of scenario files (docs/scenario.md), evaluated from Python.

Expressions are compiled once in Rust and evaluated there; this module lets you check an
expression at many points before a run.

Size limits: each source (an expression or a definition) is at most 1 MiB (1,048,576
bytes) and 262,144 tokens, and each compiled program at most 65,536 operations once
definitions are inlined. The first two are checked while the source is read, so an
oversized expression is refused at once whatever its size, with an
:class:`~etsmc.ExpressionError` naming the field, the limit and the size.

The language (names, operators, functions, definitions) is described in
docs/scenario.md; :data:`FUNCTIONS` lists the functions with their number of arguments.

Examples
--------
>>> FUNCTIONS["atan2"], FUNCTIONS["sin"]
(2, 1)
>>> import numpy as np
>>> from etsmc.expressions import evaluate
>>> evaluate("0.1*cbrt(sin(x)) + cos(2*pi*t)^2", t=np.array([0.0]), x=np.array([0.0]))
array([1.])
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _etsmc

__all__ = ["FUNCTIONS", "evaluate", "simd_level"]

#: The functions of the language and their number of arguments, from the compiler's
#: own table (``etsmc._etsmc.FUNCTIONS``), in its order.
FUNCTIONS: dict[str, int] = dict(_etsmc.FUNCTIONS)


def evaluate(
    source: str,
    *,
    t: ArrayLike,
    x: ArrayLike,
    definitions: Mapping[str, str] | None = None,
    field: str = "expression",
) -> NDArray[np.float64]:
    """Evaluate ``source`` at the points ``(t[k], x[k])``.

    Parameters
    ----------
    source
        The expression, e.g. ``"u0*cos(t) + 0.2*sin(x)"``.
    t
        Times, shape ``(n,)``.
    x
        States, shape ``(n,)`` for m = 1 or ``(n, m)``.
    definitions
        Named sub-expressions, as in a scenario's ``[definitions]``.
    field
        The name used in error messages.

    Raises
    ------
    etsmc.ExpressionError
        If the expression does not compile; ``.field`` and ``.column`` locate the fault.
    """
    tt = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
    xx = np.ascontiguousarray(x, dtype=np.float64)
    defs = [(k, v) for k, v in (definitions or {}).items()]
    return _etsmc.evaluate(source, tt, xx, definitions=defs, field=field)


def simd_level() -> str:
    """The SIMD instruction set the elementary functions run on, on this CPU.

    etsmc's ``sin``, ``exp``, ``pow`` and the other elementary functions are SLEEF's 1-ULP
    algorithms, compiled for AVX-512, AVX2 + FMA, SSE4.2 and SSE2 (NEON on aarch64) and
    chosen when the module is loaded; every level gives the same bits (README,
    Performance).

    Examples
    --------
    >>> simd_level() in ("avx512", "avx2", "sse4.2", "sse2", "neon", "scalar")
    True
    """
    return _etsmc.simd_level()
