"""The ``etsmc`` command: ``run``, ``check``, ``reproduce``, ``preset``, ``sweep`` and
``compare-triggers``.

Exit codes (also in ``etsmc --help``): see :data:`EXIT_CODES`. Every error is one line
``error: <message>`` on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import polars as pl

from etsmc import _io, _report, presets
from etsmc.errors import EtsmcError
from etsmc.result import simulate
from etsmc.scenario import Scenario

__all__ = ["EXIT_CODES", "main"]

EXIT_CODES = """\
exit codes:
  0    success
  1    `check` found followers that the leader does not reach
  2    an error, printed as one line without a traceback: a bad scenario
       (ConfigError and its subclasses, a run above --memory-budget), a run that
       failed (a state became NaN or infinite: SimulationError), a bad command
       line, an output that exists without --force, a file that cannot be read
       or written, or any other etsmc error
  130  interrupted (Ctrl-C)
"""

_UNITS = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}


def _budget(text: str) -> int | str | None:
    """``auto``, ``none`` or a size in bytes with an optional K/M/G/T suffix (binary)."""
    low = text.strip().lower()
    if low in ("auto", "none"):
        return None if low == "none" else "auto"
    digits, unit = (low[:-1], low[-1]) if low[-1:] in _UNITS else (low, "")
    try:
        return int(float(digits) * _UNITS[unit])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected auto, none or a size such as 512M, got {text!r}") from None


def _parser() -> argparse.ArgumentParser:
    from etsmc import __version__

    parser = argparse.ArgumentParser(
        prog="etsmc",
        description="Event-triggered sliding-mode consensus of multi-agent systems.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"etsmc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a scenario file, write its frames, print its summary")
    run.add_argument("scenario", type=Path, help="scenario file (TOML)")
    run.add_argument("--out", type=Path, required=True, help="directory for trajectory.parquet and events.parquet")
    run.add_argument("--record-every", type=int, default=None, help="record the trajectory every N steps")
    run.add_argument("--record", choices=("full", "events", "summary"), default=None)
    run.add_argument("--force", action="store_true", help="overwrite existing output files")
    run.add_argument(
        "--memory-budget", type=_budget, default="auto", metavar="SIZE",
        help="refuse runs whose output would exceed SIZE bytes (512M, 4G; none: no limit; "
        "default auto: half of the available memory)",
    )  # fmt: skip

    check = sub.add_parser("check", help="check a scenario file and print its graph report")
    check.add_argument("scenario", type=Path)

    rep = sub.add_parser("reproduce", help="run the paper's example, write its figures and summary.md")
    rep.add_argument("--out", type=Path, required=True)
    rep.add_argument("--dt", type=float, default=1e-4)
    rep.add_argument("--t-end", type=float, default=10.0)

    preset = sub.add_parser("preset", help="write a case of the paper's example as a scenario file")
    preset.add_argument("case", nargs="?", default="nominal", choices=presets.CASES)
    preset.add_argument("--out", type=Path, default=None, help="file to write (default: standard output)")
    preset.add_argument("--dt", type=float, default=1e-4)
    preset.add_argument("--t-end", type=float, default=10.0)

    sweep = sub.add_parser(
        "sweep", help="run a scenario once per override set of a sweep file, write sweep.parquet"
    )
    sweep.add_argument("scenario", type=Path, help="scenario file (TOML)")
    sweep.add_argument("grid", type=Path, help="sweep file (TOML): a table [grid] of key = [values], or [[runs]]")
    sweep.add_argument("--out", type=Path, required=True, help="directory for sweep.parquet")
    sweep.add_argument("--threads", type=int, default=None, help="threads (default: all cores)")
    sweep.add_argument("--progress", action="store_true", help="show a progress bar (needs tqdm)")
    sweep.add_argument("--force", action="store_true", help="overwrite an existing sweep.parquet")

    cmp = sub.add_parser(
        "compare-triggers",
        help="sweep every trigger family on a scenario (default: the paper's example), write compare.png/.parquet",
    )
    cmp.add_argument("scenario", type=Path, nargs="?", default=None,
                     help="scenario file (TOML; default: the paper's example)")  # fmt: skip
    cmp.add_argument("--out", type=Path, required=True, help="directory for compare.png and compare.parquet")
    cmp.add_argument("--dt", type=float, default=None, help="step (default: the scenario's; 1e-3 for the paper's)")
    cmp.add_argument("--t-end", type=float, default=None, help="final time (default: the scenario's; 10, the paper's)")
    cmp.add_argument("--law", choices=("cancel", "paper", "local"), default=None,
                     help="law (default: the scenario's; cancel for the paper's example)")  # fmt: skip
    cmp.add_argument("--threads", type=int, default=None, help="threads (default: all cores)")
    cmp.add_argument("--progress", action="store_true", help="show a progress bar (needs tqdm)")
    cmp.add_argument("--force", action="store_true", help="overwrite existing output files")
    return parser


def _run(args: argparse.Namespace) -> int:
    scenario = Scenario.from_toml(args.scenario)
    record = args.record or scenario.record
    names = {"full": ("trajectory", "events"), "events": ("events",)}.get(record, ())
    paths = {name: args.out / f"{name}.parquet" for name in names}
    _io.refuse_overwrite(paths.values(), force=args.force)  # before any work
    result = simulate(
        scenario, record_every=args.record_every, record=args.record, memory_budget=args.memory_budget
    )
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, path in paths.items():
        frame = getattr(result, name)
        _io.write_atomic(path, frame.write_parquet)
        written.append(str(path))
    print(_report.markdown_table(result.summary()))
    print(f"\n{result.steps} steps of dt = {result.dt:g}; wrote {', '.join(written) or 'nothing'}")
    return 0


def _check(args: argparse.Namespace) -> int:
    report = Scenario.from_toml(args.scenario).check()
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

    scenario = Scenario.from_toml(args.scenario)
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
    shown = frame.select(
        "run", *keys, "events_total", "rms_error_tail_max", "settling_time_max",
        pl.col("error").str.slice(0, 50),
    )  # fmt: skip
    print(_report.markdown_table(shown.head(20)))
    more = " (the first 20 shown)" if frame.height > 20 else ""
    failed = frame["error"].is_not_null().sum()
    print(f"\n{frame.height} runs{more}, {failed} failed; wrote {path}")
    return 0


def _compare_triggers(args: argparse.Namespace) -> int:
    from etsmc import compare

    paths = [args.out / "compare.parquet", args.out / "compare.png"]
    _io.refuse_overwrite(paths, force=args.force)
    given = None if args.scenario is None else Scenario.from_toml(args.scenario)
    base = compare.base_scenario(given, dt=args.dt, t_end=args.t_end, law=args.law)
    frame = compare.compare_triggers(base, threads=args.threads, progress=args.progress)
    args.out.mkdir(parents=True, exist_ok=True)
    _io.write_atomic(paths[0], frame.write_parquet)
    where = "paper's example" if args.scenario is None else args.scenario.name
    fig = compare.plot_compare(frame, title=f"Trigger families, {where}, law {base.controller.law}, "
                               f"dt = {base.dt:g}, T = {base.t_end:g}")  # fmt: skip
    _io.write_atomic(paths[1], lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    print(_report.markdown_table(compare.family_table(frame)))
    print(f"\n{frame.height} runs; wrote {paths[0]} and {paths[1]}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``etsmc`` and ``python -m etsmc``; returns the exit code."""
    args = _parser().parse_args(argv)
    command = {
        "run": _run, "check": _check, "reproduce": _reproduce, "preset": _preset,
        "sweep": _sweep, "compare-triggers": _compare_triggers,
    }[args.command]  # fmt: skip
    try:
        return command(args)
    except (EtsmcError, OSError) as err:  # ConfigError, SimulationError, I/O, internal errors
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
