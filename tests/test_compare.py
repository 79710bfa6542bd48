"""The trigger study: one sweep over every family, Pareto fronts, the figure and the table."""

from __future__ import annotations

import doctest
import importlib
import itertools

import numpy as np
import polars as pl
import pytest

from etsmc import compare
from etsmc.cli import main
from etsmc.compare import PAPER_RULE, compare_triggers, pareto_front

PNG = b"\x89PNG\r\n\x1a\n"

TINY = {
    "sinha2017": {"g1": [0.8], "g2": [0.8], "c0": [1e-4, 1e-2], "c1": [0.2499], "beta": [1.0]},
    "periodic": {"h": [1e-3, 1e-2, 5e-2]},
    "static": {"c0": [1e-3, 1e-1]},
    "relative": {"delta": [0.1, 0.5], "c0": [1e-3]},
    "decaying": {"c0": [1e-3], "c1": [0.1, 1.0], "beta": [1.0]},
    "dynamic": {"delta": [0.3], "lambda": [1.0], "theta": [1.0, 10.0]},
}


def brute_force_front(x, y) -> list[bool]:
    """Non-dominated by definition: no other point <= in both and < in one."""
    pts = [(a, b) for a, b in zip(x, y, strict=True)]
    ok = [a is not None and b is not None and not (np.isnan(a) or np.isnan(b)) for a, b in pts]
    return [
        ok[k]
        and not any(
            ok[q] and pts[q][0] <= pts[k][0] and pts[q][1] <= pts[k][1] and pts[q] != pts[k] for q in range(len(pts))
        )
        for k in range(len(pts))
    ]


@pytest.fixture(scope="module")
def tiny() -> pl.DataFrame:
    return compare_triggers(dt=1e-3, t_end=2.0, grids=TINY)


def test_every_family_and_the_papers_rule(tiny) -> None:
    runs = {f: len(list(itertools.product(*g.values()))) for f, g in TINY.items()}
    assert tiny.height == sum(runs.values())
    assert tiny.group_by("family", maintain_order=True).len().rows() == list(runs.items())
    assert tiny["error"].null_count() == tiny.height
    paper = tiny.filter(pl.col("paper"))
    assert paper.height == 1
    assert paper.select(*PAPER_RULE).row(0, named=True) == PAPER_RULE
    assert paper["family"].item() == "sinha2017"
    # The study measures something: the families differ, periodic(h) fires every h.
    periodic = tiny.filter(pl.col("family") == "periodic").sort("h")
    assert periodic["events_total"].to_list() == [4 * (round(2.0 / h) + 1) for h in (1e-3, 1e-2, 5e-2)]
    assert periodic["rms_error_tail_max"].is_sorted()


def test_pareto_fronts_are_the_non_dominated_runs(tiny) -> None:
    for family in compare.FAMILIES:
        rows = tiny.filter(pl.col("family") == family)
        expected = brute_force_front(rows["events_total"].to_list(), rows["rms_error_tail_max"].to_list())
        assert rows["pareto"].to_list() == expected, family
        assert any(expected)


def test_pareto_front_against_brute_force() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(0, 25))
        x = rng.integers(0, 6, n).astype(float)  # few values: many ties
        y = rng.integers(0, 6, n).astype(float)
        x[rng.random(n) < 0.1] = np.nan
        assert pareto_front(x, y).tolist() == brute_force_front(x.tolist(), y.tolist())
    assert pareto_front([1, None, 2], [1.0, 0.0, 0.5]).tolist() == [True, False, True]
    assert pareto_front([], []).tolist() == []


def test_plot_and_table(tiny, tmp_path) -> None:
    fig = compare.plot_compare(tiny, path=tmp_path / "c.png", title="tiny")
    assert (tmp_path / "c.png").read_bytes()[:8] == PNG
    ax = fig.axes[0]
    assert ax.get_xscale() == ax.get_yscale() == "log"
    labels = ax.get_legend_handles_labels()[1]
    assert labels == [*compare.FAMILIES, "eq. (27), the paper's numbers"]
    table = compare.family_table(tiny)
    assert table["family"].to_list() == [*compare.FAMILIES, "eq. (27), paper's numbers"]
    front = tiny.filter(pl.col("pareto"))
    assert table["front"][:6].to_list() == [front.filter(pl.col("family") == f).height for f in compare.FAMILIES]


def test_unknown_family() -> None:
    with pytest.raises(ValueError, match="unknown trigger family"):
        compare_triggers(grids={"bang-bang": {}})


def test_cli_writes_png_and_parquet(tmp_path, capsys) -> None:
    # The default grid at a coarse step: periods of 1, 2, 5, ..., 200 steps (up to T = 2).
    assert main(["compare-triggers", "--out", str(tmp_path), "--dt", "1e-2", "--t-end", "2"]) == 0
    assert (tmp_path / "compare.png").read_bytes()[:8] == PNG
    frame = pl.read_parquet(tmp_path / "compare.parquet")
    grids = compare.default_grids(1e-2, 2.0)
    assert grids["periodic"]["h"] == [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0]
    assert frame.height == sum(len(list(itertools.product(*g.values()))) for g in grids.values())
    assert set(frame["family"]) == set(compare.FAMILIES)
    assert frame["paper"].sum() == 1
    printed = capsys.readouterr().out
    assert "| family" in printed and "wrote" in printed


def test_docstring_examples() -> None:
    failed, attempted = doctest.testmod(importlib.import_module("etsmc.compare"))
    assert attempted > 0
    assert failed == 0
