"""``etsmc run --out DIR``: what the folder holds (frames, summary, scenario copy,
status and Parquet metadata), permissions, a bad --out found before any work, a
failed run written as partial, and Ctrl-C while writing (in process)."""

from __future__ import annotations

import hashlib
import json
import stat
from pathlib import Path
from typing import Any

import polars as pl
import pytest

import etsmc
from etsmc import cli, presets
from etsmc.cli import main
from test_output_folder import umask

ALL = ["events.parquet", "scenario.toml", "status.json", "summary.parquet", "trajectory.parquet"]
PARQUET = ["events.parquet", "summary.parquet", "trajectory.parquet"]


def scenario_file(tmp_path: Path, name: str = "paper.toml", **kw: Any) -> Path:
    path = tmp_path / name
    presets.sinha2017(**{"dt": 1e-3, "t_end": 0.5, **kw}).to_toml(path)
    return path


def one_error_line(err: str) -> str:
    assert err.startswith("error: ") and err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err
    return err


def test_the_folder_holds_frames_summary_scenario_and_metadata(tmp_path: Path, capsys: Any) -> None:
    path = scenario_file(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--record-every", "2"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ALL
    # The scenario as run: the file's, with the command line's recording options.
    ran = etsmc.Scenario.from_toml(path).with_overrides(record_every=2)
    assert etsmc.Scenario.from_toml(out / "scenario.toml") == ran
    expected = etsmc.simulate(ran)
    assert pl.read_parquet(out / "summary.parquet").equals(expected.summary())
    assert pl.read_parquet(out / "trajectory.parquet").equals(expected.trajectory)
    assert pl.read_parquet(out / "events.parquet").equals(expected.events)
    digest = hashlib.sha256((out / "scenario.toml").read_bytes()).hexdigest()
    status = json.loads((out / "status.json").read_text())
    assert status["status"] == "complete" and status["partial"] is False and status["error"] is None
    assert status["steps"] == 500 and status["dt"] == 1e-3 and status["scenario_sha256"] == digest
    assert status["etsmc_version"] == etsmc.__version__
    for name in PARQUET:
        meta = pl.read_parquet_metadata(out / name)
        assert meta["etsmc_version"] == etsmc.__version__, name
        assert float(meta["dt"]) == 1e-3 and meta["steps"] == "500"
        assert meta["scenario_sha256"] == digest and meta["partial"] == "false" and meta["status"] == "complete"


@pytest.mark.parametrize(("mask", "file", "folder"), [(0o022, 0o644, 0o755), (0o027, 0o640, 0o750)])
def test_the_files_respect_the_umask(tmp_path: Path, mask: int, file: int, folder: int) -> None:
    out = tmp_path / "out"
    with umask(mask):
        assert main(["run", str(scenario_file(tmp_path)), "--out", str(out)]) == 0
    assert stat.S_IMODE(out.stat().st_mode) == folder
    assert {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()} == dict.fromkeys(ALL, file)


# ----------------------------------------------------------------------------- bad --out, before any work


def unwritable_folder(tmp_path: Path) -> Path:
    from test_output_folder import unwritable_folder as find

    return find(tmp_path)


@pytest.mark.parametrize("case", ["a file", "missing parent", "parent is a file", "not empty", "parent not writable"])
def test_a_bad_out_is_refused_before_the_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any, case: str) -> None:
    calls: list[object] = []
    real = cli.simulate
    monkeypatch.setattr(cli, "simulate", lambda *a, **kw: calls.append(a) or real(*a, **kw))
    path = scenario_file(tmp_path)
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    out = {
        "a file": tmp_path / "file",
        "missing parent": tmp_path / "missing" / "out",
        "parent is a file": tmp_path / "file" / "out",
        "not empty": tmp_path / "full",
        "parent not writable": unwritable_folder(tmp_path) / "out" if case == "parent not writable" else None,
    }[case]
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert str(out if case in ("a file", "not empty") else out.parent) in err
    assert calls == []  # refused before simulating
    assert (tmp_path / "file").read_text() == "x" and (tmp_path / "full" / "notes.txt").read_text() == "mine"
    # The same command with a good --out does simulate (the patch is in the path taken).
    assert main(["run", str(path), "--out", str(tmp_path / "good")]) == 0
    assert len(calls) == 1


def test_force_does_not_replace_a_file(tmp_path: Path, capsys: Any) -> None:
    (tmp_path / "file").write_text("x")
    assert main(["run", str(scenario_file(tmp_path)), "--out", str(tmp_path / "file"), "--force"]) == 2
    assert "not a directory" in one_error_line(capsys.readouterr().err)
    assert (tmp_path / "file").read_text() == "x"


# ----------------------------------------------------------------------------- a failed run


def test_a_failed_run_writes_what_was_computed_marked_partial(tmp_path: Path, capsys: Any) -> None:
    path = tmp_path / "diverges.toml"
    scenario = presets.sinha2017(dt=1e-3, t_end=2.0).with_overrides({"leader.dynamics": "x^2", "leader.x0": 1.0})
    scenario.to_toml(path)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = one_error_line(captured.err)
    assert err.startswith("error: state of agent 0 became inf") and "partial" in err and str(out) in err
    assert sorted(p.name for p in out.iterdir()) == ALL
    with pytest.raises(etsmc.SimulationError) as info:
        etsmc.simulate(scenario)
    expected = etsmc.Result(info.value.partial, scenario)
    traj = pl.read_parquet(out / "trajectory.parquet")
    assert traj.equals(expected.trajectory) and 0.9 < traj["t"].max() < 2.0
    assert pl.read_parquet(out / "events.parquet").equals(expected.events)
    assert pl.read_parquet(out / "summary.parquet").equals(expected.summary())
    status = json.loads((out / "status.json").read_text())
    assert status["status"] == "partial" and status["partial"] is True
    assert status["error"] == str(info.value) and status["steps"] == expected.steps
    for name in PARQUET:
        meta = pl.read_parquet_metadata(out / name)
        assert meta["partial"] == "true" and meta["status"] == "partial" and meta["error"] == str(info.value)


# ----------------------------------------------------------------------------- Ctrl-C while writing


@pytest.mark.parametrize("at", [1, 3])
def test_ctrl_c_while_writing_leaves_no_folder_and_no_temporaries(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any, at: int
) -> None:
    path = scenario_file(tmp_path)
    out = tmp_path / "out"
    write = pl.DataFrame.write_parquet
    calls: list[int] = []

    def interrupted(self: pl.DataFrame, file: Any, *args: Any, **kw: Any) -> None:
        calls.append(1)
        write(self, file, *args, **kw)
        if len(calls) == at:
            raise KeyboardInterrupt

    monkeypatch.setattr(pl.DataFrame, "write_parquet", interrupted)
    assert main(["run", str(path), "--out", str(out)]) == 130
    assert capsys.readouterr().err == "interrupted\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper.toml"]
    # Over an existing folder with --force: the old folder stays, whole.
    monkeypatch.setattr(pl.DataFrame, "write_parquet", write)
    assert main(["run", str(path), "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(pl.DataFrame, "write_parquet", interrupted)
    calls.clear()
    assert main(["run", str(scenario_file(tmp_path, "short.toml", t_end=0.25)), "--out", str(out), "--force"]) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "paper.toml", "short.toml"]


@pytest.mark.parametrize("out", [".", "..", "sub/..", "/"])
def test_force_never_moves_the_current_directory_away(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any, out: str) -> None:
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    path = scenario_file(work)
    monkeypatch.chdir(work)
    assert main(["run", str(path), "--out", out, "--force"]) == 2
    one_error_line(capsys.readouterr().err)
    assert path.exists() and (work / "sub").is_dir()


def test_force_does_not_replace_the_folder_holding_the_scenario(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "out"
    out.mkdir()
    path = scenario_file(out)
    assert main(["run", str(path), "--out", str(out), "--force"]) == 2
    assert "inside --out" in one_error_line(capsys.readouterr().err)
    assert sorted(p.name for p in out.iterdir()) == ["paper.toml"]
