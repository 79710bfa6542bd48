"""Hardening, second round: bad ``threads`` / ``memory_budget`` values are typed errors,
oversized expressions are refused early, lambda_2 is absent (never NaN) where eig(L)
is not computed, the event index is u64, huge step counts print short."""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import _etsmc, generators, presets
from etsmc.expressions import evaluate

SHORT = presets.sinha2017(dt=1e-3, t_end=0.01)


@pytest.mark.parametrize(
    ("threads", "shown"),
    [(10**9, "1000000000"), (-1, "-1"), (0, "0"), (2**64, str(2**64)), ("abc", "'abc'"), (1.5, "1.5"),
     (True, "True"), (np.bool_(True), "True"), (1025, "1025"), (10**5000, "bits")],
    ids=["1e9", "-1", "0", "2^64", "str", "float", "bool", "np.bool_", "1025", "1e5000"],
)
def test_a_bad_thread_count_is_a_config_error_naming_it(threads: Any, shown: str) -> None:
    for call in (lambda: etsmc.simulate(SHORT, threads=threads), lambda: _etsmc.sweep(SHORT.to_dict(), [[]], threads=threads)):
        with pytest.raises(etsmc.ConfigError) as info:
            call()
        assert info.value.field == "threads"
        assert "1 to 1024" in str(info.value) and shown in str(info.value)


@pytest.mark.parametrize("threads", [1, 2, 1024, np.int64(2)])
def test_thread_counts_up_to_the_limit_run(threads: Any) -> None:
    assert etsmc.simulate(SHORT, threads=threads).steps == 10


@pytest.mark.parametrize("budget", [2**64, 2**63 + 1, -1, True, 1.5, "lots"])
def test_a_bad_memory_budget_is_a_config_error_in_the_binding_too(budget: Any) -> None:
    for call in (
        lambda: etsmc.simulate(SHORT, memory_budget=budget),
        lambda: _etsmc.simulate(SHORT._spec, memory_budget=budget),
    ):
        with pytest.raises(etsmc.ConfigError) as info:
            call()
        assert info.value.field == "memory_budget"
        assert "memory_budget" in str(info.value)


def test_a_budget_of_2_63_is_no_limit_in_practice() -> None:
    assert etsmc.simulate(SHORT, memory_budget=2**63).steps == 10
    assert _etsmc.simulate(SHORT._spec, memory_budget=2**63).steps == 10


@pytest.mark.parametrize(
    ("source", "words"),
    [("x+" * 25_000_000 + "x", ["50000001 bytes", "1048576 bytes"]),
     ("1+" * 300_000 + "1", ["more than 262144 tokens"])],
)
def test_an_oversized_expression_is_refused_naming_the_limit_and_the_size(source: str, words: list[str]) -> None:
    with pytest.raises(etsmc.ExpressionError) as info:
        evaluate(source, t=np.zeros(1), x=np.zeros(1), field="followers[1].dynamics")
    assert info.value.field == "followers[1].dynamics"
    assert "too large" in str(info.value) and all(w in str(info.value) for w in words)


def test_an_oversized_expression_in_a_scenario_is_refused() -> None:
    huge = presets.sinha2017(dt=1e-3, t_end=0.01)
    leader = etsmc.Leader(dynamics="x+" * 8_000_000 + "x", x0=huge.leader.x0)  # 16 MB
    import dataclasses

    with pytest.raises(etsmc.ExpressionError, match="1048576 bytes"):
        etsmc.simulate(dataclasses.replace(huge, leader=leader))


def test_lambda2_is_none_with_a_reason_above_the_eigen_limit() -> None:
    report = generators.swarm(2000).check()
    assert report.lambda2 is None and report.eig_l == ()
    assert any("not computed" in w and "300" in w and "O(N^3)" in w for w in report.warnings)
    assert "lambda_2:    not computed" in str(report)
    small = generators.swarm(30, seed=1).check()
    assert isinstance(small.lambda2, float) and np.isfinite(small.lambda2)


def test_the_event_index_is_u32() -> None:
    events = etsmc.simulate(SHORT, record="events").events
    assert events is not None and events.schema["k"] == pl.UInt32


def test_a_huge_step_count_prints_in_scientific_notation() -> None:
    with pytest.raises(etsmc.ConfigError) as info:
        etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=1e300))
    assert "1e303" in str(info.value) and len(str(info.value)) < 150
