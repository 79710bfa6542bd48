"""Every bad file or option value given to ``etsmc`` (run as a subprocess) exits 2 with
exactly one line ``error: ...`` on stderr and no traceback."""

from __future__ import annotations

import concurrent.futures
import random
import subprocess
import sys
from pathlib import Path

import pytest

from etsmc import presets

GOOD_GRID = "[grid]\ndt = [1e-3]\n"
HUGE = "9" * 400


def scenario_text() -> str:
    return presets.sinha2017(dt=1e-3, t_end=0.1).to_toml()


def replace_line(text: str, key: str, value: str) -> str:
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith(f"{key} = "))
    lines[k] = f"{key} = {value}"
    return "\n".join(lines) + "\n"


def files(folder: Path) -> dict[str, Path]:
    good = scenario_text()
    rng = random.Random(5)
    contents: dict[str, bytes] = {
        "good.toml": good.encode(),
        "grid.toml": GOOD_GRID.encode(),
        "binary.toml": b"\xff\xfe" + bytes(rng.randrange(256) for _ in range(4000)),
        "latin1.toml": good.encode() + "# caf\xe9\n".encode("latin-1"),  # valid TOML but for the encoding
        "nul.toml": good.encode() + b"\x00\x00",
        "deep.toml": b"a = " + b"[" * 100_000 + b"]" * 100_000 + b"\n",
        "deep_table.toml": b"a = " + b"{b = " * 50_000 + b"1" + b"}" * 50_000 + b"\n",
        "huge_t_end.toml": replace_line(good, "t_end", HUGE).encode(),
        "huge_x0.toml": replace_line(good, "x0", HUGE).encode(),
        "huge_negative_x0.toml": replace_line(good, "x0", "-" + HUGE).encode(),
        "huge_record_every.toml": replace_line(good, "record_every", HUGE).encode(),
        "huge_float.toml": replace_line(good, "t_end", "1e400").encode(),
        "empty.toml": b"",
        "binary_grid.toml": b"\x80" * 100,
        "deep_grid.toml": b"[grid]\ndt = " + b"[" * 100_000 + b"]" * 100_000 + b"\n",
    }
    paths = {}
    for name, data in contents.items():
        paths[name] = folder / name
        paths[name].write_bytes(data)
    (folder / "a_directory.toml").mkdir()
    paths["a_directory.toml"] = folder / "a_directory.toml"
    return paths


# (name, argv with {dir} (the files above) and {out} (a fresh path) in it)
CASES: list[tuple[str, list[str]]] = [
    *[
        (f"run {name}", ["run", "{dir}/" + name, "--out", "{out}"])
        for name in (
            "binary.toml", "latin1.toml", "nul.toml", "deep.toml", "deep_table.toml", "huge_t_end.toml",
            "huge_x0.toml", "huge_negative_x0.toml", "huge_record_every.toml", "huge_float.toml",
            "empty.toml", "a_directory.toml", "missing.toml",
        )
    ],  # fmt: skip
    ("check binary", ["check", "{dir}/binary.toml"]),
    ("check deep", ["check", "{dir}/deep.toml"]),
    ("check huge", ["check", "{dir}/huge_x0.toml"]),
    ("sweep binary grid", ["sweep", "{dir}/good.toml", "{dir}/binary_grid.toml", "--out", "{out}"]),
    ("sweep deep grid", ["sweep", "{dir}/good.toml", "{dir}/deep_grid.toml", "--out", "{out}"]),
    ("sweep binary scenario", ["sweep", "{dir}/binary.toml", "{dir}/grid.toml", "--out", "{out}"]),
    *[
        (f"--memory-budget {value!r}", ["run", "{dir}/good.toml", "--out", "{out}", f"--memory-budget={value}"])
        for value in ("inf", "-inf", "nan", "1e30", "", "-5", "0", "12Q", "M", "1e400k")
    ],
    *[
        (f"sweep --threads {value!r}", ["sweep", "{dir}/good.toml", "{dir}/grid.toml", "--out", "{out}", f"--threads={value}"])
        for value in ("-1", "0", "99999999999", "1025", "two", "1.5", "")
    ],
    ("compare-triggers --threads 0", ["compare-triggers", "--out", "{out}", "--threads=0"]),
    *[
        (f"--record-every {value!r}", ["run", "{dir}/good.toml", "--out", "{out}", f"--record-every={value}"])
        for value in ("0", "-3", "1.5", HUGE, "x")
    ],
    *[
        (f"preset {flag} {value!r}", ["preset", flag, value])
        for flag in ("--dt", "--t-end") for value in ("nan", "inf", "-1", "0")
    ],
    ("--out is a file", ["run", "{dir}/good.toml", "--out", "{dir}/good.toml"]),
    ("--out parent missing", ["run", "{dir}/good.toml", "--out", "{dir}/missing/out"]),
    ("--record unknown", ["run", "{dir}/good.toml", "--out", "{out}", "--record", "all"]),
    ("unknown option", ["run", "{dir}/good.toml", "--out", "{out}", "--fast"]),
    ("no --out", ["run", "{dir}/good.toml"]),
    ("unknown command", ["runn", "{dir}/good.toml"]),
    ("no command", []),
]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, subprocess.CompletedProcess[str]]:
    """Runs every case once, two at a time (a subprocess is mostly interpreter start-up)."""
    folder = tmp_path_factory.mktemp("bad")
    files(folder)

    def run(case: tuple[str, list[str]]) -> subprocess.CompletedProcess[str]:
        name, argv = case
        out = folder / f"out-{CASES.index(case)}"
        args = [a.format(dir=folder, out=out) for a in argv]
        return subprocess.run(
            [sys.executable, "-m", "etsmc", *args], capture_output=True, text=True, timeout=120, errors="replace"
        )

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        return dict(zip((name for name, _ in CASES), pool.map(run, CASES), strict=True))


@pytest.mark.parametrize("name", [name for name, _ in CASES])
def test_a_bad_file_or_option_is_one_error_line(outcomes: dict[str, subprocess.CompletedProcess[str]], name: str) -> None:
    proc = outcomes[name]
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1 and proc.stderr.endswith("\n"), proc.stderr


def test_the_messages_name_the_problem(outcomes: dict[str, subprocess.CompletedProcess[str]]) -> None:
    assert "binary.toml: not a UTF-8 text file" in outcomes["run binary.toml"].stderr
    assert "deep.toml: invalid TOML: arrays or tables nested too deeply" in outcomes["run deep.toml"].stderr
    assert "leader.x0: an integer of 400 digits is out of range" in outcomes["run huge_x0.toml"].stderr
    assert "simulation.t_end" in outcomes["run huge_t_end.toml"].stderr
    assert "--memory-budget" in outcomes["--memory-budget 'inf'"].stderr
    assert "--threads: expected an integer in 1..1024, got '0'" in outcomes["sweep --threads '0'"].stderr
    assert "--record-every" in outcomes["--record-every '0'"].stderr
    assert "binary_grid.toml: not a UTF-8 text file" in outcomes["sweep binary grid"].stderr
