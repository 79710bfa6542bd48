"""Ctrl-C and safe output (issue 5, item 6).

A long run or sweep stopped by SIGINT (sent by a timer thread, as a terminal's Ctrl-C
would arrive) raises KeyboardInterrupt within 0.2 s of the signal; a sweep keeps the
runs it finished. ``etsmc run --out`` writes each file atomically and refuses to
overwrite without ``--force``.
"""

from __future__ import annotations

import concurrent.futures
import doctest
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import polars as pl
import pytest

import etsmc
from etsmc import _io, presets
from etsmc.cli import main

PROMPT = 0.2  # seconds from the signal to KeyboardInterrupt


def interrupt(call: Callable[[], Any], *, after: float = 0.4) -> tuple[KeyboardInterrupt, float]:
    """Runs ``call``, sends SIGINT to this process ``after`` seconds in; returns the
    KeyboardInterrupt and how long after the signal it arrived."""
    sent: list[float] = []

    def fire() -> None:
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(after, fire)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            call()
        stopped = time.perf_counter()
    finally:
        timer.cancel()
        timer.join()
    assert sent, "the call ended before the signal was sent"
    return info.value, stopped - sent[0]


# ----------------------------------------------------------------------------- runs


def test_ctrl_c_stops_a_long_run() -> None:
    long = presets.sinha2017("matched", dt=1e-4, t_end=2000.0)  # 2e7 steps: ~30 s
    _, delay = interrupt(lambda: etsmc.simulate(long, record="summary"))
    assert delay < PROMPT


def test_ctrl_c_stops_a_long_recorded_run() -> None:
    long = presets.sinha2017(dt=1e-4, t_end=500.0)
    _, delay = interrupt(lambda: etsmc.simulate(long, record_every=1000))
    assert delay < PROMPT


@pytest.mark.parametrize("threads", [1, 2])
def test_ctrl_c_stops_a_parallel_swarm(threads: int) -> None:
    from test_determinism import PARALLEL, swarm

    big = swarm(PARALLEL, seed=3, t_end=500.0, dt=1e-3)  # 5e5 steps of 2148 agents
    _, delay = interrupt(lambda: etsmc.simulate(big, record="summary", threads=threads))
    assert delay < PROMPT


def test_the_interpreter_survives_and_runs_again() -> None:
    long = presets.sinha2017(dt=1e-4, t_end=2000.0)
    interrupt(lambda: etsmc.simulate(long, record="summary"), after=0.2)
    short = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.5))
    assert short.steps == 500


# ----------------------------------------------------------------------------- sweeps

BASE = presets.sinha2017("matched", dt=1e-4, t_end=10.0)  # ~0.15 s per run
RUNS = etsmc.grid({"controller.K": [float(k) for k in range(5, 105)], "trigger.c0": [1e-4, 1e-3]})  # 200


@pytest.mark.parametrize("threads", [1, 2])
def test_ctrl_c_stops_a_long_sweep_and_keeps_finished_runs(threads: int) -> None:
    err, delay = interrupt(lambda: etsmc.sweep(BASE, RUNS, threads=threads), after=0.8)
    assert delay < PROMPT
    partial = getattr(err, "partial", None)
    assert isinstance(partial, pl.DataFrame)
    reference = etsmc.sweep(BASE, RUNS[:2], threads=1)
    assert partial.schema == reference.schema
    assert 1 <= partial.height < len(RUNS)
    assert partial["error"].null_count() == partial.height  # finished runs, not failures
    done = partial.sort("run")
    # The kept runs are complete: identical to running them again.
    again = etsmc.sweep(BASE, [RUNS[i] for i in done["run"].to_list()], threads=1)
    assert done.drop("run").equals(again.drop("run"))


def test_ctrl_c_stops_a_sweep_on_an_executor() -> None:
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        err, delay = interrupt(lambda: etsmc.sweep(BASE, RUNS, executor=pool, chunk_size=4), after=0.8)
    assert delay < PROMPT
    partial = getattr(err, "partial", None)
    assert isinstance(partial, pl.DataFrame) and partial.height < len(RUNS)


# ----------------------------------------------------------------------------- atomic files


def test_write_atomic_uses_a_temporary_file_beside_the_target(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    seen: list[Path] = []

    def writer(tmp: Path) -> None:
        seen.append(tmp)
        assert not target.exists()  # nothing under the final name while writing
        tmp.write_bytes(b"new")

    assert _io.write_atomic(target, writer) == target
    assert target.read_bytes() == b"new"
    assert seen[0].parent == tmp_path and seen[0] != target and not seen[0].exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


@pytest.mark.parametrize("failure", [OSError("disk full"), KeyboardInterrupt()])
def test_write_atomic_leaves_the_old_file_on_failure(tmp_path: Path, failure: BaseException) -> None:
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")

    def writer(tmp: Path) -> None:
        tmp.write_bytes(b"half of the n")
        raise failure

    with pytest.raises(type(failure)):
        _io.write_atomic(target, writer)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_io_docstring_examples() -> None:
    failed, attempted = doctest.testmod(_io)
    assert attempted > 0 and failed == 0


# ----------------------------------------------------------------------------- etsmc run --out


def scenario_file(tmp_path: Path, **kw: Any) -> Path:
    path = tmp_path / "paper.toml"
    presets.sinha2017(**{"dt": 1e-3, "t_end": 0.5, **kw}).to_toml(path)
    return path


def test_run_refuses_to_overwrite_without_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scenario_file(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"trajectory.parquet", "events.parquet", "summary.parquet", "scenario.toml", "status.json"}
    capsys.readouterr()
    # A long scenario: refused before any work.
    long = scenario_file(tmp_path, dt=1e-4, t_end=1000.0)
    start = time.perf_counter()
    assert main(["run", str(long), "--out", str(out)]) == 2
    assert time.perf_counter() - start < 1.0
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert "already exist" in err and "--force" in err and str(out) in err and "trajectory.parquet" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # Any file counts, not only those this run would write: the folder is one run's.
    for name in before:
        if name != "status.json":
            (out / name).unlink()
    assert main(["run", str(path), "--out", str(out), "--record", "events"]) == 2
    assert "status.json" in capsys.readouterr().err
    # An empty folder is no obstacle.
    (out / "status.json").unlink()
    assert main(["run", str(scenario_file(tmp_path)), "--out", str(out), "--record", "events"]) == 0


def test_run_with_force_overwrites(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["run", str(scenario_file(tmp_path, t_end=0.5)), "--out", str(out)]) == 0
    assert main(["run", str(scenario_file(tmp_path, t_end=0.25)), "--out", str(out), "--force"]) == 0
    assert pl.read_parquet(out / "trajectory.parquet")["t"].max() == pytest.approx(0.25)
    assert sorted(p.name for p in out.iterdir()) == [
        "events.parquet", "scenario.toml", "status.json", "summary.parquet", "trajectory.parquet"
    ]  # fmt: skip
    # The folder is replaced whole: a run that records no trajectory leaves none behind.
    assert main(["run", str(scenario_file(tmp_path)), "--out", str(out), "--force", "--record", "events"]) == 0
    assert not (out / "trajectory.parquet").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "paper.toml"]


def test_run_writes_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    out = tmp_path / "out"
    path = scenario_file(tmp_path)
    assert main(["run", str(path), "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(self: pl.DataFrame, file: Any, *args: Any, **kw: Any) -> None:
        Path(file).write_bytes(b"PAR1 half a file")
        raise OSError("No space left on device")

    monkeypatch.setattr(pl.DataFrame, "write_parquet", broken)
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(out), "--force"]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # old files intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "paper.toml"]  # no temporaries


def test_ctrl_c_in_the_command_exits_130_and_writes_nothing(tmp_path: Path) -> None:
    long = scenario_file(tmp_path, dt=1e-4, t_end=2000.0)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "etsmc", "run", str(long), "--out", str(out), "--record-every", "10000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        time.sleep(2.0)  # imports, reading, then well into the 2e7 steps
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        sent = time.perf_counter()
        _, err = proc.communicate(timeout=10)
        took = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert err.strip() == "interrupted"
    assert took < 1.0
    assert not out.exists() or list(out.iterdir()) == []
