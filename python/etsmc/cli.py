"""The ``etsmc`` command: ``run``, ``check``, ``reproduce`` and ``preset``.

Exit codes: 0 success; 1 a failed run (non-finite state) or a graph that does not
pass its check; 2 a bad scenario or command line (``error: <message>`` on stderr,
no traceback); 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from etsmc import _report, presets
from etsmc.errors import ConfigError, SimulationError
from etsmc.result import simulate
from etsmc.scenario import Scenario

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    from etsmc import __version__

    parser = argparse.ArgumentParser(
        prog="etsmc", description="Event-triggered sliding-mode consensus of multi-agent systems."
    )
    parser.add_argument("--version", action="version", version=f"etsmc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a scenario file, write its frames, print its summary")
    run.add_argument("scenario", type=Path, help="scenario file (TOML)")
    run.add_argument("--out", type=Path, required=True, help="directory for trajectory.parquet and events.parquet")
    run.add_argument("--record-every", type=int, default=None, help="record the trajectory every N steps")
    run.add_argument("--record", choices=("full", "events", "summary"), default=None)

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
    return parser


def _run(args: argparse.Namespace) -> int:
    scenario = Scenario.from_toml(args.scenario)
    result = simulate(scenario, record_every=args.record_every, record=args.record)
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, frame in (("trajectory", result.trajectory), ("events", result.events)):
        if frame is not None:
            path = args.out / f"{name}.parquet"
            frame.write_parquet(path)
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``etsmc`` and ``python -m etsmc``; returns the exit code."""
    args = _parser().parse_args(argv)
    command = {"run": _run, "check": _check, "reproduce": _reproduce, "preset": _preset}[args.command]
    try:
        return command(args)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
