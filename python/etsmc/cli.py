"""The ``etsmc`` command: ``run``, ``check``, ``reproduce``, ``preset``, ``sweep`` and
``compare-triggers``.

Exit codes (also in ``etsmc --help``): see :data:`EXIT_CODES`. Every error is one line
``error: <message>`` on stderr, never a traceback.

``etsmc sweep`` and ``etsmc compare-triggers`` write every run, failed ones as rows
with their error; they print each failed run's error in full after their table and
exit 2 when any run failed.

``etsmc run FILE --out DIR`` creates the directory ``DIR`` holding
``trajectory.parquet`` and ``events.parquet`` (as ``--record`` keeps them),
``summary.parquet``, ``scenario.toml`` (the scenario as run, recording options
applied) and ``status.json``. They are written into a hidden ``.DIR.<random>.tmp``
beside ``DIR`` and moved into place together (:func:`etsmc._io.write_folder`): ``DIR``
holds all of them or none, Ctrl-C included; ``--force`` replaces an existing ``DIR``
whole (other files in it go too; a ``DIR`` holding the scenario file or the current
directory is refused). The parent of ``DIR`` must exist. Every Parquet file carries the key-value
metadata ``status`` (complete/partial), ``partial`` (true/false), ``error``,
``etsmc_version``, ``dt``, ``steps`` and ``scenario_sha256`` (of the text of
``scenario.toml``), the same as ``status.json`` (read it with
``polars.read_parquet_metadata``; polars before ``write_parquet(metadata=)`` existed
writes ``status.json`` only). A run that fails (SimulationError) writes the steps
before the failure with ``status = partial`` and the error message, and exits 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import inspect
import json
import math
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import polars as pl

from etsmc import _io, _report, _toml, presets
from etsmc.errors import EtsmcError, SimulationError, config_error
from etsmc.result import Result, simulate
from etsmc.scenario import Scenario

__all__ = ["EXIT_CODES", "main"]

EXIT_CODES = """\
exit codes:
  0    success
  1    `check` found followers that the leader does not reach
  2    an error, printed as one line without a traceback: a bad scenario
       (ConfigError and its subclasses, a file that is not UTF-8 or not TOML, a run
       above --memory-budget), a run that failed (a state became NaN or infinite:
       SimulationError; `run --out` still writes the steps before it, marked
       partial in status.json and the Parquet metadata), a `sweep` or
       `compare-triggers` of which any run failed (all runs are still written,
       each failed run's error printed after the table), a bad command line or
       option value, a bad --out (a file; a non-empty directory without --force;
       a parent that is missing or not writable: found before any work), a file
       that cannot be read or written, or any other etsmc error
  130  interrupted (Ctrl-C)
"""

_SHOWN = 20  # the rows of a sweep's table, and the failed runs whose errors are printed
_FAILED_RUNS = f"""\
A run that fails (a bad override, a state that became NaN or infinite) is a row with
its error; the other runs go on. After the table, the failed runs' errors are printed
in full, one line each (the first {_SHOWN}; all are in the error column of the Parquet
file). Exit status 2 when any run failed, after writing all runs (etsmc --help).
"""

_UNITS = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
MAX_BYTES = 2**63 - 1  # --memory-budget: at most 8 EiB (an i64/u64 on every platform)
MAX_THREADS = 1024  # --threads: the most a run or sweep takes
MAX_COUNT = 2**63 - 1  # --record-every


def _budget(text: str) -> int | str | None:
    """``auto``, ``none`` or a positive size in bytes with an optional K/M/G/T suffix
    (binary), at most :data:`MAX_BYTES`."""
    low = text.strip().lower()
    if low in ("auto", "none"):
        return None if low == "none" else "auto"
    digits, unit = (low[:-1], low[-1]) if low[-1:] in ("k", "m", "g", "t") else (low, "")
    try:
        size = float(digits) * _UNITS[unit]
    except ValueError:
        size = math.nan
    if not (math.isfinite(size) and 1 <= size <= MAX_BYTES):
        raise argparse.ArgumentTypeError(
            f"expected auto, none or a size from 1 byte to 8E such as 512M, got {text!r}"
        )
    return int(size)


def _int_in(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``low..high``."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer in {low}..{high}, got {text!r}")
        return value

    return parse


def _positive_float(text: str) -> float:
    """An argparse type: a finite number above 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number above 0, got {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    """Errors as one line ``error: ...`` (no usage block), exit 2."""

    def error(self, message: str) -> Any:
        message = " ".join(message.split())
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    from etsmc import __version__

    parser = _Parser(
        prog="etsmc",
        description="Event-triggered sliding-mode consensus of multi-agent systems.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"etsmc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a scenario file, write its frames, print its summary")
    run.add_argument("scenario", type=Path, help="scenario file (TOML)")
    run.add_argument(
        "--out", type=Path, required=True,
        help="directory to create for trajectory.parquet, events.parquet, summary.parquet, "
        "scenario.toml and status.json (written all together or not at all)",
    )  # fmt: skip
    run.add_argument(
        "--record-every", type=_int_in(1, MAX_COUNT), default=None, metavar="N",
        help="record the trajectory every N steps",
    )  # fmt: skip
    run.add_argument("--record", choices=("full", "events", "summary"), default=None)
    run.add_argument(
        "--events", choices=("sampled", "located"), default=None,
        help="check the triggers at the grid points (sampled) or locate their crossings in "
        "continuous time (located); default: the scenario's",
    )  # fmt: skip
    run.add_argument(
        "--on-zeno", choices=("error", "stop", "regularize"), default=None,
        help="located runs: what a Zeno follower does (default: the scenario's)",
    )  # fmt: skip
    run.add_argument("--force", action="store_true", help="replace an existing, non-empty --out directory whole")
    run.add_argument(
        "--memory-budget", type=_budget, default="auto", metavar="SIZE",
        help="refuse runs whose output would exceed SIZE bytes (512M, 4G; none: no limit; "
        "default auto: half of the available memory)",
    )  # fmt: skip

    check = sub.add_parser("check", help="check a scenario file and print its graph report")
    check.add_argument("scenario", type=Path)

    rep = sub.add_parser("reproduce", help="run the paper's example, write its figures and summary.md")
    rep.add_argument("--out", type=Path, required=True)
    rep.add_argument("--dt", type=_positive_float, default=1e-4)
    rep.add_argument("--t-end", type=_positive_float, default=10.0)

    preset = sub.add_parser("preset", help="write a case of the paper's example as a scenario file")
    preset.add_argument("case", nargs="?", default="nominal", choices=presets.CASES)
    preset.add_argument("--out", type=Path, default=None, help="file to write (default: standard output)")
    preset.add_argument("--dt", type=_positive_float, default=1e-4)
    preset.add_argument("--t-end", type=_positive_float, default=10.0)

    sweep = sub.add_parser(
        "sweep", help="run a scenario once per override set of a sweep file, write sweep.parquet",
        epilog=_FAILED_RUNS, formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    sweep.add_argument("scenario", type=Path, help="scenario file (TOML)")
    sweep.add_argument("grid", type=Path, help="sweep file (TOML): a table [grid] of key = [values], or [[runs]]")
    sweep.add_argument("--out", type=Path, required=True, help="directory for sweep.parquet")
    sweep.add_argument(
        "--threads", type=_int_in(1, MAX_THREADS), default=None, metavar="N",
        help=f"threads, 1..{MAX_THREADS} (default: all cores)",
    )  # fmt: skip
    sweep.add_argument("--progress", action="store_true", help="show a progress bar (needs tqdm)")
    sweep.add_argument("--force", action="store_true", help="overwrite an existing sweep.parquet")

    cmp = sub.add_parser(
        "compare-triggers",
        help="sweep every trigger family on a scenario (default: the paper's example), write compare.png/.parquet",
        epilog=_FAILED_RUNS, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmp.add_argument("scenario", type=Path, nargs="?", default=None,
                     help="scenario file (TOML; default: the paper's example)")  # fmt: skip
    cmp.add_argument("--out", type=Path, required=True, help="directory for compare.png and compare.parquet")
    cmp.add_argument("--dt", type=_positive_float, default=None, help="step (default: the scenario's; 1e-3 for the paper's)")
    cmp.add_argument("--t-end", type=_positive_float, default=None,
                     help="final time (default: the scenario's; 10, the paper's)")  # fmt: skip
    cmp.add_argument("--law", choices=("cancel", "paper", "local"), default=None,
                     help="law (default: the scenario's; cancel for the paper's example)")  # fmt: skip
    cmp.add_argument(
        "--signal", choices=("tracking", "sigma"), default=None,
        help="the signal every trigger watches (default: the scenario's trigger.signal; tracking for "
        "the paper's example; the local law needs sigma unless every follower is pinned)",
    )  # fmt: skip
    cmp.add_argument(
        "--threads", type=_int_in(1, MAX_THREADS), default=None, metavar="N",
        help=f"threads, 1..{MAX_THREADS} (default: all cores)",
    )  # fmt: skip
    cmp.add_argument(
        "--events", choices=("sampled", "located"), default=None,
        help="sampled or located events (located: on_zeno = regularize); default: the scenario's",
    )  # fmt: skip
    cmp.add_argument("--progress", action="store_true", help="show a progress bar (needs tqdm)")
    cmp.add_argument("--force", action="store_true", help="overwrite existing output files")
    return parser


def _load(path: Path) -> Scenario:
    """:meth:`Scenario.from_toml` for the command line: a file that is not UTF-8 TOML is
    a :class:`ConfigError` naming the file (:func:`etsmc._toml.load`), and so is a value
    that escapes the scenario's reader as an OverflowError, TypeError or ValueError (a
    last line of defence; none is known)."""
    data = _toml.load(path)  # OSError: exit 2 in main()
    try:
        return Scenario.from_dict(data)
    except EtsmcError:
        raise
    except (OverflowError, TypeError, ValueError, RecursionError) as err:
        raise config_error(None, f"{path}: {_one_line(err)}") from None


def _parquet_writer(frame: pl.DataFrame, metadata: dict[str, str]) -> Callable[[Path], None]:
    if _PARQUET_METADATA:
        return lambda path: frame.write_parquet(path, metadata=metadata)
    return lambda path: frame.write_parquet(path)  # polars too old: status.json only


_PARQUET_METADATA = "metadata" in inspect.signature(pl.DataFrame.write_parquet).parameters


def _run(args: argparse.Namespace) -> int:
    from etsmc import __version__

    scenario = _load(args.scenario)
    changes = {k: v for k, v in (("record_every", args.record_every), ("record", args.record)) if v is not None}
    if changes:
        scenario = dataclasses.replace(scenario, **changes)
    located = {k: v for k, v in (("events", args.events), ("on_zeno", args.on_zeno)) if v is not None}
    if located:
        scenario = scenario.with_overrides(located)
    _io.check_folder(args.out, force=args.force)  # before any work
    if args.out.resolve() in args.scenario.resolve().parents:
        raise FileExistsError(f"{args.scenario} is inside --out {args.out}, which the run replaces whole")
    failure: SimulationError | None = None
    try:
        result = simulate(scenario, memory_budget=args.memory_budget)
    except SimulationError as err:
        if getattr(err, "partial", None) is None:
            raise
        failure, result = err, Result(err.partial, scenario)
    toml = scenario.to_toml()
    status: dict[str, Any] = {
        "status": "partial" if failure else "complete",
        "partial": failure is not None,
        "error": None if failure is None else _one_line(failure),
        "etsmc_version": __version__,
        "dt": result.dt,
        "steps": result.steps,
        "scenario_sha256": hashlib.sha256(toml.encode("utf-8")).hexdigest(),
    }
    metadata = {k: ("" if v is None else str(v).lower() if isinstance(v, bool) else str(v)) for k, v in status.items()}
    summary = result.summary()
    frames = {"trajectory": result.trajectory, "events": result.events, "summary": summary}
    files: dict[str, Callable[[Path], object]] = {
        f"{name}.parquet": _parquet_writer(frame, metadata) for name, frame in frames.items() if frame is not None
    }
    files["scenario.toml"] = lambda path: path.write_text(toml, encoding="utf-8")
    status["files"] = [*files, "status.json"]
    files["status.json"] = lambda path: path.write_text(json.dumps(status, indent=2) + "\n", encoding="utf-8")
    _io.write_folder(args.out, files, force=args.force)
    print(_report.markdown_table(summary))
    what = "the run up to the failure" if failure else "the run"
    print(f"\n{result.steps} steps of dt = {result.dt:g}; wrote {what} to {args.out}: {', '.join(files)}")
    if failure is not None:
        print(f"error: {_one_line(failure)}; wrote the steps before it to {args.out} (partial)", file=sys.stderr)
        return 2
    return 0


def _check(args: argparse.Namespace) -> int:
    report = _load(args.scenario).check()
    print(report)
    return 0 if report.reachable else 1


def _reproduce(args: argparse.Namespace) -> int:
    from etsmc.reproduce import reproduce

    path = reproduce(args.out, dt=args.dt, t_end=args.t_end, progress=lambda m: print(m, file=sys.stderr))
    print(f"wrote {path} and the figures in {path.parent}")
    return 0


def _preset(args: argparse.Namespace) -> int:
    text = presets.sinha2017(args.case, dt=args.dt, t_end=args.t_end).to_toml(args.out)
    if args.out is None:
        sys.stdout.write(text)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from etsmc.sweeps import load_grid, sweep

    scenario = _load(args.scenario)
    overrides = load_grid(args.grid)
    path = args.out / "sweep.parquet"
    _io.refuse_overwrite([path], force=args.force)  # before any work
    try:
        frame = sweep(scenario, overrides, threads=args.threads, progress=args.progress)
    except KeyboardInterrupt as err:
        partial = getattr(err, "partial", None)
        if partial is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            kept = _io.write_atomic(args.out / "sweep.partial.parquet", partial.write_parquet)
            print(f"{err}; wrote the finished runs to {kept}", file=sys.stderr)
        raise
    args.out.mkdir(parents=True, exist_ok=True)
    _io.write_atomic(path, frame.write_parquet)
    keys = frame.columns[1 : frame.columns.index("events_total")]  # the override columns
    shown = frame.select("run", *keys, "events_total", "rms_error_tail_max", "settling_time_max")
    print(_report.markdown_table(shown.head(_SHOWN)))
    more = f" (the first {_SHOWN} shown)" if frame.height > _SHOWN else ""
    failed = _print_failures(frame, [f"run {run}" for run in frame["run"]], path)
    print(f"\n{frame.height} runs{more}, {failed} failed; wrote {path}")
    return _failed_runs(failed, frame.height, path)


def _print_failures(frame: pl.DataFrame, names: Sequence[str], path: Path) -> int:
    """Prints the error of each failed run of ``frame`` (the first :data:`_SHOWN`) in
    full, one line each (a table column would cut them), run k named ``names[k]``;
    returns the number of failed runs."""
    failed = [(name, error) for name, error in zip(names, frame["error"], strict=True) if error is not None]
    for name, error in failed[:_SHOWN]:
        print(f"{name}: error: {error}")
    if len(failed) > _SHOWN:
        print(f"... and {len(failed) - _SHOWN} more failed runs: see the error column of {path}")
    return len(failed)


def _failed_runs(failed: int, runs: int, path: Path) -> int:
    """The exit code of a sweep of ``runs`` runs, ``failed`` of them failed, written
    to ``path``: 2 (with one line on stderr) when any failed."""
    if failed:
        print(f"error: {failed} of {runs} runs failed (their errors above); wrote all runs to {path}", file=sys.stderr)
        return 2
    return 0


def _compare_triggers(args: argparse.Namespace) -> int:
    from etsmc import compare

    paths = [args.out / "compare.parquet", args.out / "compare.png"]
    _io.refuse_overwrite(paths, force=args.force)
    given = None if args.scenario is None else _load(args.scenario)
    base = compare.base_scenario(given, dt=args.dt, t_end=args.t_end, law=args.law)
    if args.events is not None:
        # A located comparison regularizes Zeno rules (the paper's), so every run finishes.
        located = {"events": args.events, "on_zeno": "regularize"} if args.events == "located" else {}
        base = base.with_overrides(located or {"events": "sampled"})
    frame = compare.compare_triggers(base, signal=args.signal, threads=args.threads, progress=args.progress)
    args.out.mkdir(parents=True, exist_ok=True)
    _io.write_atomic(paths[0], frame.write_parquet)
    where = "paper's example" if args.scenario is None else args.scenario.name
    fig = compare.plot_compare(frame, title=f"Trigger families, {where}, law {base.controller.law}, "
                               f"dt = {base.dt:g}, T = {base.t_end:g}")  # fmt: skip
    _io.write_atomic(paths[1], lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    print(_report.markdown_table(compare.family_table(frame)))
    names = [f"{family} {label}" for family, label in frame.select("family", "label").iter_rows()]
    failed = _print_failures(frame, names, paths[0])
    print(f"\n{frame.height} runs, {failed} failed; wrote {paths[0]} and {paths[1]}")
    return _failed_runs(failed, frame.height, paths[0])


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``etsmc`` and ``python -m etsmc``; returns the exit code."""
    try:
        # --help, --version and a bad command line (one error line, exit 2) raise SystemExit.
        args = _parser().parse_args(argv)
        command = {
            "run": _run, "check": _check, "reproduce": _reproduce, "preset": _preset,
            "sweep": _sweep, "compare-triggers": _compare_triggers,
        }[args.command]  # fmt: skip
        try:
            code = command(args)
            if argv is None:  # the process's own command line: done; a Ctrl-C now changes nothing
                signal.signal(signal.SIGINT, signal.SIG_IGN)
            return code
        except (EtsmcError, OSError) as err:  # ConfigError, SimulationError, I/O, internal errors
            print(f"error: {_one_line(err)}", file=sys.stderr)
            return 2
        except (OverflowError, TypeError, ValueError, RecursionError) as err:
            # The last line of defence: a value that got past the scenario's checks and
            # failed in a conversion (a number too large for the compiled module, say).
            # No case is known (tests/test_cli_errors.py); it keeps the promise of one line.
            print(f"error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        if argv is None:  # the process's own command line: a second Ctrl-C still exits 130, quietly
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("interrupted", file=sys.stderr)
        return 130

if __name__ == "__main__":
    sys.exit(main())
