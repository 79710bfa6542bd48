"""Sweeps: grids, identical frames on every executor and thread count, failed runs kept,
Ctrl-C keeps the finished runs, the ``etsmc sweep`` command."""

from __future__ import annotations

import concurrent.futures
import doctest
import importlib
import multiprocessing
import os
import signal
import threading
import time

import numpy as np
import polars as pl
import pytest
from polars.testing import assert_frame_equal

import etsmc
from etsmc import presets
from etsmc.cli import main
from etsmc.sweeps import METRICS, load_grid

GRID = {"controller.K": [5.0, 15.0], "trigger.c0": [1e-4, 1e-2], "dt": [1e-3, 2e-3]}


@pytest.fixture(scope="module")
def base() -> etsmc.Scenario:
    return presets.sinha2017(dt=1e-3, t_end=0.5)


@pytest.fixture(scope="module")
def reference(base) -> pl.DataFrame:
    return etsmc.sweep(base, GRID)


def test_grid_is_the_cartesian_product() -> None:
    runs = etsmc.grid({"a.b": [1, 2, 3]}, c=["x", "y"], d__e=[0.5])
    assert len(runs) == 6
    assert runs[0] == {"a.b": 1, "c": "x", "d.e": 0.5}
    assert runs[1] == {"a.b": 1, "c": "y", "d.e": 0.5}
    assert runs[-1] == {"a.b": 3, "c": "y", "d.e": 0.5}
    assert {(r["a.b"], r["c"]) for r in runs} == {(a, c) for a in (1, 2, 3) for c in "xy"}
    assert etsmc.grid() == [{}]
    assert etsmc.grid(a=[]) == []
    with pytest.raises(etsmc.ConfigError, match="expected a list"):
        etsmc.grid(a="abc")


def test_frame_schema_and_metrics_against_simulate(base, reference) -> None:
    assert reference.columns == ["run", *GRID, *METRICS, "error"]
    assert reference["run"].to_list() == list(range(8))
    assert reference.select(*GRID).rows() == [tuple(r.values()) for r in etsmc.grid(GRID)]
    assert reference["error"].null_count() == 8
    assert reference["events_total"].dtype == pl.UInt64
    # Every row against the per-follower summary of a separate full run, aggregated here.
    for row, overrides in zip(reference.iter_rows(named=True), etsmc.grid(GRID), strict=True):
        s = etsmc.simulate(base.with_overrides(overrides)).summary()
        assert row["events_total"] == s["events"].sum()
        assert row["events_per_step_mean"] == pytest.approx(s["events_per_step"].mean(), rel=1e-12)
        assert row["iet_min"] == s["iet_min"].min()
        assert row["iet_max"] == s["iet_max"].max()
        settle = s["settling_time"]
        assert row["settling_time_max"] == (None if settle.null_count() else settle.max())
        assert row["final_error_max"] == s["final_error"].max()
        assert row["rms_error_max"] == s["rms_error"].max()
        assert row["rms_error_tail_max"] == s["rms_error_tail"].max()
        assert row["control_effort_total"] == pytest.approx(s["control_effort"].sum(), rel=1e-12)
    # The grid matters: not every run is the same.
    assert reference["events_total"].n_unique() > 1


@pytest.mark.parametrize("threads", [1, 2])
def test_same_frame_whatever_the_thread_count(base, reference, threads) -> None:
    assert_frame_equal(etsmc.sweep(base, GRID, threads=threads), reference)
    assert_frame_equal(etsmc.sweep(base, GRID, threads=threads, chunk_size=3), reference)


def test_same_frame_through_a_thread_pool(base, reference) -> None:
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        assert_frame_equal(etsmc.sweep(base, GRID, executor=ex), reference)
        assert_frame_equal(etsmc.sweep(base, GRID, executor=ex, chunk_size=3), reference)


def test_same_frame_through_a_process_pool(base, reference) -> None:
    # spawn: the workers import etsmc afresh, as they would on another machine.
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as ex:
        assert_frame_equal(etsmc.sweep(base, GRID, executor=ex, chunk_size=2), reference)


def test_same_frame_through_dask(base, reference) -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert_frame_equal(etsmc.sweep(base, GRID, executor=client, chunk_size=3), reference)


def test_a_failed_run_has_its_message_and_the_others_are_kept(base, reference) -> None:
    overrides = etsmc.grid(GRID)
    bad = [
        {"dt": 1.0, "t_end": 0.5},  # dt > t_end: refused by the core
        {"followers[1].dynamics": "exp(x)"},  # diverges: a non-finite state
        {"controller.gain": 1.0},  # an override the scenario does not have
        {"controller.law": "nope"},
    ]
    mixed = overrides[:3] + bad + overrides[3:]
    frame = etsmc.sweep(base, mixed, threads=2)
    assert frame.height == 12
    errors = frame["error"].to_list()
    assert errors[:3] == [None] * 3 and errors[7:] == [None] * 5
    assert "simulation.dt" in errors[3]
    assert "agent 1" in errors[4] and "at t =" in errors[4]
    assert "controller.gain" in errors[5]
    assert "law" in errors[6]
    assert frame[3:7].select(*METRICS).null_count().row(0) == (4,) * len(METRICS)
    good = frame.filter(pl.col("error").is_null()).select(*GRID, *METRICS)
    assert_frame_equal(good, reference.select(*GRID, *METRICS))


def test_override_values_that_are_not_numbers(base) -> None:
    trigger = etsmc.Trigger.periodic(1e-2)
    frame = etsmc.sweep(base, [{"trigger": trigger}, {"controller.law": "cancel"}, {}])
    # A table (here a Trigger) is flat columns, one per key.
    assert frame["trigger.rule"].to_list() == ["periodic", None, None]
    assert frame["trigger.h"].to_list() == [1e-2, None, None]
    assert frame["trigger.signal"].to_list() == ["tracking", None, None]
    assert frame["controller.law"].to_list() == [None, "cancel", None]
    assert frame["events_total"][0] == 4 * (int(round(0.5 / 1e-2)) + 1)  # periodic: every h
    assert frame["error"].null_count() == 3


def test_a_list_of_numbers_is_a_list_column(base) -> None:
    # An x0 or offset override is a list of floats per run, not its text.
    frame = etsmc.sweep(base, [{"followers[1].x0": [1.5]}, {"followers[1].x0": np.array([2])}, {}])
    assert frame.schema["followers[1].x0"] == pl.List(pl.Float64)
    assert frame["followers[1].x0"].to_list() == [[1.5], [2.0], None]
    assert frame["error"].null_count() == 3
    mixed = etsmc.sweep(base, [{"leader.x0": [0.0]}, {"leader.x0": "zero"}])
    assert mixed["leader.x0"].to_list() == ["[0.0]", "zero"]  # not all lists of numbers: text
    assert mixed["error"][1] is not None


def test_empty_and_bad_arguments(base) -> None:
    empty = etsmc.sweep(base, [])
    assert empty.height == 0
    assert empty.columns == ["run", *METRICS, "error"]
    with pytest.raises(TypeError, match="Scenario"):
        etsmc.sweep({}, [])
    with pytest.raises(etsmc.ConfigError, match="overrides") as err:
        etsmc.sweep(base, [1.0])
    assert err.value.field == "overrides[0]"
    with pytest.raises(etsmc.ConfigError, match="chunk_size") as err:
        etsmc.sweep(base, [{}], chunk_size=0)
    assert err.value.field == "chunk_size"


def test_progress_bar(base, reference, capsys) -> None:
    assert_frame_equal(etsmc.sweep(base, GRID, progress=True), reference)
    assert "8/8" in capsys.readouterr().err


def test_ctrl_c_keeps_the_finished_runs() -> None:
    base = presets.sinha2017(dt=1e-3, t_end=10.0)
    overrides = [{"controller.K": 10.0 + k / 100} for k in range(400)]  # ~10 s on one thread
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as err:
            etsmc.sweep(base, overrides, threads=1)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 8.0
    partial = err.value.partial
    assert 0 < partial.height < 400
    assert partial["error"].null_count() == partial.height
    # The finished runs are those a fresh sweep of the same overrides gives.
    again = etsmc.sweep(base, overrides[: partial.height])
    assert_frame_equal(partial, again)


def test_load_grid(tmp_path) -> None:
    path = tmp_path / "grid.toml"
    path.write_text('[grid]\ndt = [1e-3, 5e-4]\n"followers[2].x0" = [1.0]\n[grid.trigger]\nc0 = [0.1, 0.2]\n')
    assert load_grid(path) == etsmc.grid({"dt": [1e-3, 5e-4], "followers[2].x0": [1.0], "trigger.c0": [0.1, 0.2]})
    path.write_text("[[runs]]\ndt = 1e-3\n[[runs]]\ncontroller = {K = 3.0}\n")
    assert load_grid(path) == [{"dt": 1e-3}, {"controller.K": 3.0}]
    for text, match in [
        ("[grid]\ndt = [1]\n[[runs]]\ndt = 1\n", "either"),
        ("", "either"),
        ("[grids]\n", "grids"),
        ("grid = 3\n", "table"),
        ("runs = [1, 2]\n", "array of tables"),
        ("[grid\n", "invalid TOML"),
    ]:
        path.write_text(text)
        with pytest.raises(etsmc.ConfigError, match=match):
            load_grid(path)


def test_cli_sweep_writes_parquet(tmp_path, capsys) -> None:
    scenario = tmp_path / "scenario.toml"
    presets.sinha2017(dt=1e-3, t_end=0.5).to_toml(scenario)
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\ndt = [1e-3, 2e-3, 1.0]\n[grid.controller]\nK = [5.0, 15.0]\n")
    out = tmp_path / "out"
    # dt = 1.0 is above t_end = 0.5: runs 4 and 5 (K = 5, 15) fail, the others are kept,
    # and the command exits 2 after writing them all.
    assert main(["sweep", str(scenario), str(grid), "--out", str(out), "--threads", "2"]) == 2
    captured = capsys.readouterr()
    printed = captured.out
    assert "6 runs, 2 failed" in printed
    assert "| run |" in printed and "controller.K" in printed
    frame = pl.read_parquet(out / "sweep.parquet")
    expected = etsmc.sweep(etsmc.Scenario.from_toml(scenario), load_grid(grid))
    assert_frame_equal(frame, expected)
    failed = frame.filter(pl.col("error").is_not_null())
    assert failed["run"].to_list() == [4, 5]
    for run, error in failed.select("run", "error").iter_rows():
        assert f"run {run}: error: {error}\n" in printed  # in full
    assert captured.err == f"error: 2 of 6 runs failed (their errors above); wrote all runs to {out / 'sweep.parquet'}\n"
    # Not over an existing file without --force.
    assert main(["sweep", str(scenario), str(grid), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["sweep", str(scenario), str(grid), "--out", str(out), "--force"]) == 2
    capsys.readouterr()
    # Every run fine: exit 0.
    grid.write_text("[grid]\ndt = [1e-3, 2e-3]\n")
    assert main(["sweep", str(scenario), str(grid), "--out", str(out), "--force"]) == 0
    captured = capsys.readouterr()
    assert "2 runs, 0 failed" in captured.out and ": error:" not in captured.out and captured.err == ""


def test_cli_sweep_prints_the_first_failures_and_counts_the_rest(tmp_path, capsys) -> None:
    scenario = tmp_path / "scenario.toml"
    presets.sinha2017(dt=1e-3, t_end=0.5).to_toml(scenario)
    grid = tmp_path / "grid.toml"
    # 25 runs, every one with dt above t_end: all fail before their first step.
    grid.write_text("[grid]\ndt = [%s]\n" % ", ".join(str(1.0 + k) for k in range(25)))
    out = tmp_path / "out"
    assert main(["sweep", str(scenario), str(grid), "--out", str(out)]) == 2
    printed = capsys.readouterr().out
    lines = [line for line in printed.splitlines() if ": error: " in line]
    assert [line.split(":")[0] for line in lines] == [f"run {k}" for k in range(20)]
    assert f"... and 5 more failed runs: see the error column of {out / 'sweep.parquet'}" in printed
    assert "25 runs (the first 20 shown), 25 failed" in printed
    assert pl.read_parquet(out / "sweep.parquet")["error"].null_count() == 0


def test_docstring_examples() -> None:
    module = importlib.import_module("etsmc.sweeps")
    failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert attempted > 0
    assert failed == 0


def test_chunks_cover_every_run_once() -> None:
    from etsmc.sweeps import _chunks

    for n, size in [(1, None), (63, None), (64, None), (65, None), (1000, None), (10, 3), (10, 100)]:
        chunks = _chunks(n, size)
        assert np.concatenate([list(c) for c in chunks]).tolist() == list(range(n))
        assert len(chunks) <= 64 or size is not None
