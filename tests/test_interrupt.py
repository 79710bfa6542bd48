"""Ctrl-C and safe output (issue 5, item 6).

A long run or sweep stopped by SIGINT (sent by a timer thread, as a terminal's Ctrl-C
would arrive) raises KeyboardInterrupt within 0.2 s of the signal; a sweep keeps the
runs it finished. ``etsmc run --out`` writes each file atomically and refuses to
overwrite without ``--force``.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import doctest
import json
import os
import random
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
from etsmc import _io, generators, presets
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


def test_ctrl_c_while_a_scenario_is_made() -> None:
    """Making a scenario compiles its expressions (each bounded by the size limits, their
    sum not): 48 distinct expressions of 36,000 operations take about 3 s. The build
    cannot stop half-way, so it runs on a thread of its own and Ctrl-C returns at once."""
    from etsmc import Follower, Graph

    def big(k: int) -> str:
        return " + ".join(f"{k}.{i:05d}*sin(x + {i})" for i in range(9000))

    followers = [Follower(dynamics=big(k), x0=1.0) for k in range(1, 49)]
    base = presets.sinha2017(dt=1e-3, t_end=0.01)
    _, delay = interrupt(lambda: base.with_overrides(followers=followers, graph=Graph(pinning=[1.0] * 48)), after=0.5)
    assert delay < PROMPT
    # The interpreter goes on (the abandoned build ends by itself).
    assert etsmc.simulate(base).steps == 10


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


def test_ctrl_c_stops_a_run_logging_an_event_at_every_step_at_once() -> None:
    # Every follower fires at every step (periodic, h = dt): a second in, the log holds
    # millions of events. A stopped run must return without building the summary (its
    # inter-event medians sort all of them, which took a large part of a second).
    every = dataclasses.replace(
        presets.sinha2017(dt=1e-4, t_end=1000.0), trigger=etsmc.Trigger(rule="periodic", params={"h": 1e-4})
    )
    _, delay = interrupt(lambda: etsmc.simulate(every, record="events", memory_budget=None), after=1.0)
    assert delay < 0.5  # generous: the promise is PROMPT


def test_ctrl_c_stops_the_factorization_of_a_large_h() -> None:
    # The centralized laws factorize the dense H (N x N) before the first step: about
    # 1.5 s at N = 2000 here (36 s at N = 4000). The signal comes in the middle of it.
    big = generators.swarm(2000, law="paper", dt=1e-3, t_end=10.0)
    _, delay = interrupt(lambda: etsmc.simulate(big, threads=1), after=0.3)
    assert delay < 0.5  # generous: the promise is PROMPT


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
    # A few windows of 16 runs done (a sweep steps a window's runs together, about 0.05 s
    # per run, and keeps them or loses them together), far from all 200: at least 4 s,
    # and on a loaded machine three times what one window takes now.
    start = time.perf_counter()
    etsmc.sweep(BASE, RUNS[:16], threads=1)
    window = time.perf_counter() - start
    err, delay = interrupt(lambda: etsmc.sweep(BASE, RUNS, threads=threads), after=max(4.0, 3 * window))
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
    # No budget: the event log's bound (every follower at every step) would be above
    # the default of half the available memory on a busy machine. The launcher says
    # "ready" once the imports are done (a Ctrl-C during them is the interpreter's), so a
    # slow, loaded machine cannot send the signal too early.
    proc = launch(long, out, "--record-every", "10000", "--memory-budget", "none")
    try:
        time.sleep(1.0)  # reading, then well into the 2e7 steps (minutes of work)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        sent = time.perf_counter()
        _, err = proc.communicate(timeout=30)
        took = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert err.strip() == "interrupted"
    # Within a few steps' check of the flag, not at the end of the run: a bound loose
    # enough for a loaded machine, far below the run's minutes.
    assert took < 10.0
    assert not out.exists() or list(out.iterdir()) == []


# ----------------------------------------------------------------------------- Ctrl-C at any instant of run --out

# The command as `etsmc` runs it (main() reads sys.argv), in a launcher that ignores
# SIGINT while importing (a Ctrl-C during `import polars` is the interpreter's, not the
# command's) and says "ready" once main() is about to start.
LAUNCHER = (
    "import signal, sys\n"
    "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
    "import etsmc.cli\n"
    "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
    "print('ready', flush=True)\n"
    "sys.exit(etsmc.cli.main())\n"
)
RUN_FILES = ["events.parquet", "scenario.toml", "status.json", "summary.parquet", "trajectory.parquet"]


def launch(scenario: Path, out: Path, *extra: str) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, "run", str(scenario), "--out", str(out), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None and proc.stdout.readline() == "ready\n"
    return proc


def assert_complete(out: Path, rows: int) -> None:
    assert sorted(p.name for p in out.iterdir()) == RUN_FILES
    assert pl.read_parquet(out / "trajectory.parquet").height == rows
    for name in ("events.parquet", "summary.parquet"):
        pl.read_parquet(out / name)
    assert json.loads((out / "status.json").read_text())["status"] == "complete"
    etsmc.Scenario.from_toml(out / "scenario.toml")


def hidden(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name.startswith(".")]


def wait_for_writing(proc: subprocess.Popen[str], folder: Path) -> float | None:
    """Waits until the run's hidden temporary folder appears beside its output (the
    writing has begun); returns the time, or None if the process ended first."""
    while proc.poll() is None:
        if any(name.endswith(".tmp") for name in hidden(folder)):  # not check_folder's .probe
            return time.perf_counter()
        time.sleep(0.002)
    return None


def test_ctrl_c_at_random_instants_of_run_out_leaves_all_or_nothing(tmp_path: Path) -> None:
    """SIGINT at seeded random instants of ``etsmc run --out``, some anywhere in the
    run, most while its ~0.5 s of Parquet are being written (one of them twice, 10 ms
    apart): exit 130 (0 if it had finished), no hidden temporary left beside the
    folder, and the folder absent or as before, or complete."""
    scenario = tmp_path / "big.toml"
    presets.sinha2017(dt=1e-4, t_end=20.0).to_toml(scenario)  # 1e6 trajectory rows
    rows = 200_001 * 5
    old_scenario = scenario_file(tmp_path, t_end=0.25)
    # An uninterrupted run, for how long it takes and how long its writing takes.
    start = time.perf_counter()
    proc = launch(scenario, tmp_path / "baseline")
    began = wait_for_writing(proc, tmp_path)
    while proc.poll() is None and hidden(tmp_path):
        time.sleep(0.002)
    ended = time.perf_counter()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and began is not None, err
    assert_complete(tmp_path / "baseline", rows)
    took, writing = ended - start, ended - began
    assert writing > 0.1  # the test is about this window; a much faster machine needs more rows
    rng = random.Random(20261215)
    plans = [("any", rng.uniform(0.0, took), 1) for _ in range(2)]
    plans += [("writing", rng.uniform(0.0, writing), 1) for _ in range(4)]
    plans += [("writing", rng.uniform(0.0, writing), 2)]
    outcomes = []
    for k, (when, delay, signals) in enumerate(plans):
        out = tmp_path / f"out{k}"
        force = k % 2 == 1
        before = None
        if force:  # over an existing folder: it must stay whole or be replaced whole
            assert main(["run", str(old_scenario), "--out", str(out), "--force"]) == 0
            before = {p.name: p.read_bytes() for p in out.iterdir()}
        proc = launch(scenario, out, *(["--force"] if force else []))
        try:
            if when == "writing":
                wait_for_writing(proc, tmp_path)
            time.sleep(delay)
            for _ in range(signals):
                proc.send_signal(signal.SIGINT)
                time.sleep(0.01)
            _, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert "Traceback" not in err, err
        assert proc.returncode in (0, 130), err
        if proc.returncode == 130:
            assert err == "interrupted\n"
        assert hidden(tmp_path) == []
        if out.exists() and {p.name: p.read_bytes() for p in out.iterdir()} != before:
            assert_complete(out, rows)
            outcomes.append((when, proc.returncode, "complete"))
        else:
            assert proc.returncode == 130
            outcomes.append((when, proc.returncode, "as before"))
    print(took, writing, outcomes)
    assert ("writing", 130, "as before") in outcomes  # some signal did stop the writing
