"""The expression language's elementary functions against mpmath (README, Performance:
SIMD elementary functions): each is within 1 ULP of the exact value over its domain.

The reference is mpmath at 60 significant digits, rounded once to the nearest double; the
error of a value is ``|got - exact| / ulp(exact)`` in units of the last place of the exact
value. The measured maximum of every function is printed (``pytest -s tests/test_ulp.py``)
and must not exceed 1.0, the bound of SLEEF's ``u10`` algorithms that etsmc uses.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from etsmc.expressions import evaluate

mpmath.mp.dps = 60
RNG = np.random.default_rng(20261215)
N = 1500


def spread(lo: float, hi: float, n: int = N) -> np.ndarray:
    """Points uniform in ``[lo, hi]`` and log-uniform in magnitude up to ``max(|lo|, |hi|)``
    (both signs where the interval has them), so small, medium and large arguments all
    appear."""
    uniform = RNG.uniform(lo, hi, n // 2)
    big = max(abs(lo), abs(hi))
    small = lo if lo > 0 else 1e-12
    mags = np.exp(RNG.uniform(math.log(small), math.log(big), n - n // 2))
    signs = RNG.choice([-1.0, 1.0], n - n // 2) if lo < 0 else np.ones(n - n // 2)
    values = np.clip(mags * signs, lo, hi)
    return np.concatenate([uniform, values])


# name: (mpmath function, domain)
UNARY = {
    "sin": (mpmath.sin, spread(-1e6, 1e6)),
    "cos": (mpmath.cos, spread(-1e6, 1e6)),
    "tan": (mpmath.tan, spread(-1e4, 1e4)),
    "asin": (mpmath.asin, spread(-1.0, 1.0)),
    "acos": (mpmath.acos, spread(-1.0, 1.0)),
    "atan": (mpmath.atan, spread(-1e8, 1e8)),
    "sinh": (mpmath.sinh, spread(-700.0, 700.0)),
    "cosh": (mpmath.cosh, spread(-700.0, 700.0)),
    "tanh": (mpmath.tanh, spread(-20.0, 20.0)),
    "exp": (mpmath.exp, spread(-700.0, 700.0)),
    "log": (mpmath.log, spread(1e-300, 1e300)),
    "cbrt": (lambda v: mpmath.sign(v) * mpmath.cbrt(abs(v)), spread(-1e300, 1e300)),  # the real root
}


def ulp_error(got: float, exact: mpmath.mpf) -> float:
    want = float(exact)
    if want == 0.0:
        return 0.0 if got == 0.0 else math.inf
    return float(abs(mpmath.mpf(got) - exact) / math.ulp(want))


def worst(errors: list[float]) -> float:
    return max(errors) if errors else 0.0


@pytest.mark.parametrize("name", sorted(UNARY))
def test_function_is_within_one_ulp_of_mpmath(name: str) -> None:
    exact_fn, xs = UNARY[name]
    got = evaluate(f"{name}(x)", t=np.zeros(len(xs)), x=xs)
    errors = [ulp_error(float(g), exact_fn(mpmath.mpf(float(x)))) for g, x in zip(got, xs, strict=True)]
    measured = worst(errors)
    print(f"{name}: max {measured:.3f} ULP over {len(xs)} arguments in [{xs.min():.3g}, {xs.max():.3g}]")
    assert measured <= 1.0, f"{name}: {measured} ULP at x = {xs[int(np.argmax(errors))]!r}"


def test_pow_and_atan2_are_within_one_ulp_of_mpmath() -> None:
    a = np.exp(RNG.uniform(math.log(1e-3), math.log(1e3), N))
    b = RNG.uniform(-30.0, 30.0, N)
    got = evaluate("pow(x[0], x[1])", t=np.zeros(N), x=np.column_stack([a, b]))
    errs = [
        ulp_error(float(g), mpmath.power(mpmath.mpf(float(p)), mpmath.mpf(float(q))))
        for g, p, q in zip(got, a, b, strict=True)
    ]
    print(f"pow: max {worst(errs):.3f} ULP over {N} pairs")
    assert worst(errs) <= 1.0
    y, x = RNG.uniform(-1e3, 1e3, N), RNG.uniform(-1e3, 1e3, N)
    got = evaluate("atan2(x[0], x[1])", t=np.zeros(N), x=np.column_stack([y, x]))
    errs = [
        ulp_error(float(g), mpmath.atan2(mpmath.mpf(float(p)), mpmath.mpf(float(q))))
        for g, p, q in zip(got, y, x, strict=True)
    ]
    print(f"atan2: max {worst(errs):.3f} ULP over {N} pairs")
    assert worst(errs) <= 1.0


def test_special_values_follow_ieee() -> None:
    inf, nan = math.inf, math.nan
    cases = {
        "sin": [(0.0, 0.0), (-0.0, -0.0), (inf, nan), (nan, nan)],
        "exp": [(0.0, 1.0), (-inf, 0.0), (inf, inf), (1000.0, inf), (-1000.0, 0.0)],
        "log": [(1.0, 0.0), (0.0, -inf), (-1.0, nan), (inf, inf)],
        "cbrt": [(-8.0, -2.0), (27.0, 3.0), (-inf, -inf)],
        "tanh": [(inf, 1.0), (-inf, -1.0)],
    }
    for name, pairs in cases.items():
        xs = np.array([p[0] for p in pairs])
        got = evaluate(f"{name}(x)", t=np.zeros(len(xs)), x=xs)
        for g, (x, want) in zip(got, pairs, strict=True):
            if math.isnan(want):
                assert math.isnan(g), (name, x, g)
            else:
                assert g == want and math.copysign(1, g) == math.copysign(1, want), (name, x, g)
