"""The expression compiler against numpy, through the Python API."""

from __future__ import annotations

import numpy as np
import pytest

import etsmc
from etsmc.expressions import FUNCTIONS, evaluate

RNG = np.random.default_rng(7)
N = 200
T = RNG.uniform(-3.0, 3.0, N)
X = RNG.uniform(-4.0, 4.0, N)
X01 = RNG.uniform(-1.2, 1.2, N)  # around the domain of asin / acos

UNARY = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan": np.arctan,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "tanh": np.tanh,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "cbrt": np.cbrt,
    "abs": np.abs,
    "sign": np.sign,
    "floor": np.floor,
    "ceil": np.ceil,
}
BINARY = {
    "atan2": np.arctan2,
    "min": np.fmin,
    "max": np.fmax,
    "pow": np.power,
}


def close(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape
    nan = np.isnan(want)
    np.testing.assert_array_equal(np.isnan(got), nan)
    # Ulp-level differences in large arguments (sin(pi^2 t^2) at t = 3) allow 1e-12.
    np.testing.assert_allclose(got[~nan], want[~nan], rtol=1e-12, atol=1e-12)


def test_the_function_table_is_the_documented_one() -> None:
    assert set(FUNCTIONS) == set(UNARY) | set(BINARY)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy warns on log(-1) etc.
@pytest.mark.parametrize("name", sorted(UNARY))
def test_unary_function_matches_numpy(name: str) -> None:
    xs = X01 if name in ("asin", "acos") else X
    close(evaluate(f"{name}(x)", t=T, x=xs), UNARY[name](xs))
    close(evaluate(f"{name}(t)", t=T, x=xs), UNARY[name](T))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("name", sorted(BINARY))
def test_binary_function_matches_numpy(name: str) -> None:
    close(evaluate(f"{name}(x, t)", t=T, x=X), BINARY[name](X, T))
    close(evaluate(f"{name}(t, 0.5*x)", t=T, x=X), BINARY[name](T, 0.5 * X))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_operators_and_precedence_match_numpy() -> None:
    cases = {
        "x + t*2 - 3/x": X + T * 2 - 3 / X,
        "-x^2": -(X**2),
        "2^-x": 2.0 ** (-X),
        "x**3 - t": X**3 - T,
        "(x + 1)*(t - 1)/2": (X + 1) * (T - 1) / 2,
        "2^3^0.5": np.full(N, 2.0 ** (3.0**0.5)),
        "pi*e + x": np.pi * np.e + X,
    }
    for src, want in cases.items():
        close(evaluate(src, t=T, x=X), want)


def test_the_papers_expressions() -> None:
    u0 = 2 * np.cos(0.1 * np.pi * T) / (1 + np.exp(-T))
    defs = {"u0": "2*cos(0.1*pi*t)/(1 + exp(-t))"}
    close(evaluate("u0*cos(t) + 0.2*sin(x)", t=T, x=X, definitions=defs), u0 * np.cos(T) + 0.2 * np.sin(X))
    close(
        evaluate("0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)", t=T, x=X),
        0.1 * np.cbrt(np.sin(X)) + np.cos(2 * np.pi * T) ** 2 + np.exp(-T),
    )
    close(evaluate("sin(x) + cos(exp(-x*t))", t=T, x=X), np.sin(X) + np.cos(np.exp(-X * T)))
    close(evaluate("0.3*sin(pi^2*t^2)", t=T, x=X), 0.3 * np.sin(np.pi**2 * T**2))


def test_vector_state() -> None:
    xs = RNG.uniform(-2, 2, (N, 3))
    got = evaluate("x[0]*x[1] - sin(x[2])", t=T, x=xs)
    close(got, xs[:, 0] * xs[:, 1] - np.sin(xs[:, 2]))


@pytest.mark.parametrize(
    ("source", "column", "needle"),
    [
        ("sin(x) + foo", 10, "foo"),
        ("2 $ 3", 3, "$"),
        ("atan2(x)", 1, "atan2"),
        ("1 +", 4, "end"),
        ("sin(x", 4, ""),
    ],
)
def test_bad_expressions_name_field_and_column(source: str, column: int, needle: str) -> None:
    with pytest.raises(etsmc.ExpressionError) as info:
        evaluate(source, t=T[:2], x=X[:2], field="followers[2].dynamics")
    err = info.value
    assert isinstance(err, etsmc.ConfigError) and isinstance(err, ValueError)
    assert err.field == "followers[2].dynamics"
    assert "followers[2].dynamics" in str(err)
    assert needle in str(err)
    if source != "sin(x":
        assert err.column == column
    else:
        assert err.column >= 1


def test_unknown_names_in_a_scenario_name_field_and_column() -> None:
    sc = etsmc.presets.sinha2017("nominal", dt=1e-2, t_end=0.1)
    d = sc.to_dict()
    d["followers"][2]["dynamics"] = "-x*cos(t) - sinn(x)"
    with pytest.raises(etsmc.ExpressionError) as info:
        etsmc.simulate(etsmc.Scenario.from_dict(d))
    assert info.value.field == "followers[3].dynamics"
    assert info.value.column == 13
