"""The ``etsmc`` command, in process through ``main(argv)`` and once as ``python -m etsmc``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

from etsmc import presets
from etsmc.cli import main
from etsmc.reproduce import FIGURES

PNG = b"\x89PNG\r\n\x1a\n"


def assert_reproduced(out: Path) -> str:
    for case in presets.CASES:
        for kind in FIGURES:
            png = out / f"{case}_{kind}.png"
            assert png.read_bytes()[:8] == PNG, png
            assert png.stat().st_size > 5000, png
    text = (out / "summary.md").read_text()
    assert "## The paper's claims against what we measure" in text
    for case in presets.CASES:
        assert f"| {case} " in text
    for claim in ("finite time", "No Zeno", "minimal", "rejected completely", "large disturbance", "Formation"):
        assert claim in text
    assert text.count("Verdict: **") >= 6
    assert "beta = 1 violates" in text
    return text


def test_reproduce_in_process(tmp_path, capsys) -> None:
    assert main(["reproduce", "--out", str(tmp_path), "--dt", "1e-3"]) == 0
    text = assert_reproduced(tmp_path)
    assert "dt = 0.001, t_end = 10" in text
    # the finding of README, "Where we deviate from the paper, and why": eq. (27) fires at
    # consecutive steps
    assert "**No Zeno behaviour** (V-A, figs. 4-7; section VI)." in text
    no_zeno = next(line for line in text.splitlines() if "**No Zeno behaviour**" in line)
    assert no_zeno.endswith("Verdict: **does not hold**.")
    assert "wrote" in capsys.readouterr().out


def test_reproduce_as_module(tmp_path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "etsmc", "reproduce", "--out", str(tmp_path), "--dt", "1e-3", "--t-end", "2"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert "t_end = 2" in assert_reproduced(tmp_path)


def test_run_writes_parquet_and_prints_the_summary(tmp_path, capsys) -> None:
    scenario = tmp_path / "paper.toml"
    presets.sinha2017("formation", dt=1e-3, t_end=1.0).to_toml(scenario)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    traj = pl.read_parquet(out / "trajectory.parquet")
    events = pl.read_parquet(out / "events.parquet")
    assert traj.columns == ["t", "agent", "x", "e", "sigma", "u"]
    assert traj.height == 1001 * 5
    assert events.columns == ["agent", "k", "step", "t", "iet", "iet_steps", "reason", "s", "g", "u"]
    printed = capsys.readouterr().out
    assert printed.startswith("| agent | events |")
    assert len([line for line in printed.splitlines() if line.startswith("|")]) == 2 + 4


def test_run_with_summary_only_writes_the_summary_and_the_scenario(tmp_path, capsys) -> None:
    scenario = tmp_path / "paper.toml"
    presets.sinha2017(dt=1e-3, t_end=0.5).to_toml(scenario)
    assert main(["run", str(scenario), "--out", str(tmp_path / "o"), "--record", "summary"]) == 0
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["scenario.toml", "status.json", "summary.parquet"]
    assert "summary.parquet, scenario.toml, status.json" in capsys.readouterr().out


def test_check_prints_the_report(tmp_path, capsys) -> None:
    scenario = tmp_path / "paper.toml"
    assert main(["preset", "nominal", "--out", str(scenario)]) == 0
    assert main(["check", str(scenario)]) == 0
    out = capsys.readouterr().out
    assert "eig(L):      {0, 1, 1, 1}" in out
    assert "lambda_2:    1" in out
    assert "beta" in out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[simulation\nt_end = 1\n", "invalid TOML"),
        ("[simulation]\nt_end = 1.0\ndtt = 0.1\n", "unknown key 'dtt' in [simulation]"),
    ],
)
def test_bad_scenario_exits_2_with_one_line(tmp_path, capsys, text, message) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    for command in (["run", str(path), "--out", str(tmp_path / "o")], ["check", str(path)]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_bad_expression_exits_2(tmp_path, capsys) -> None:
    path = tmp_path / "bad.toml"
    text = presets.sinha2017(dt=1e-3, t_end=0.1).to_toml()
    path.write_text(text.replace('dynamics = "u0*cos(t) + 0.2*sin(x)"', 'dynamics = "sin(x"', 1))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "leader.dynamics" in err


def test_missing_file_exits_2(tmp_path, capsys) -> None:
    assert main(["check", str(tmp_path / "nope.toml")]) == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_preset_toml_runs_through_the_cli(tmp_path, capsys) -> None:
    assert main(["preset", "matched", "--dt", "1e-3", "--t-end", "0.5"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "m.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 0


def test_failed_run_exits_2(tmp_path, capsys) -> None:
    path = tmp_path / "diverges.toml"
    presets.sinha2017(dt=1e-3, t_end=2.0).with_overrides({"leader.dynamics": "x^2", "leader.x0": 1.0}).to_toml(path)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.startswith("error: state of agent 0 became inf")


def test_help_says_a_sweep_with_a_failed_run_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "a `sweep` or `compare-triggers` of which any run failed" in text
    for command in ("sweep", "compare-triggers"):
        with pytest.raises(SystemExit) as exit_:
            main([command, "--help"])
        assert exit_.value.code == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "Exit status 2 when any run failed, after writing all runs" in text
