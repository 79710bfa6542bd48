"""Parameter sweeps: many runs of one scenario, one row of summary metrics per run.

:func:`sweep` runs a scenario once per set of overrides (:meth:`Scenario.with_overrides`
keys), all runs in one call of the compiled module by default (parallel over runs in
Rust, each run on one thread), or in chunks on any :class:`concurrent.futures.Executor`
or :class:`dask.distributed.Client`. :func:`grid` makes the override sets of a
cartesian product.

Every run is computed the same way, by one thread, whatever the executor, the number
of chunks and the thread count, so the frame is identical in every case.
"""

from __future__ import annotations

import concurrent.futures  # noqa: F401 - documented executor type
import itertools
import math
import numbers
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from etsmc import _toml
from etsmc.errors import ConfigError, config_error
from etsmc.scenario import Scenario, _override_items

__all__ = ["METRICS", "grid", "load_grid", "sweep"]

METRICS: dict[str, str] = {
    "events_total": "events of all followers, the initial samples included",
    "events_per_step_mean": "mean over followers of (events - 1) / steps",
    "iet_min": "smallest inter-event time of any follower (null: no follower fired twice)",
    "iet_max": "largest inter-event time of any follower",
    "settling_time_max": "last follower to settle (null if any follower never settles)",
    "final_error_max": "largest |e_i(t_end)|",
    "rms_error_max": "largest RMS tracking error over the whole run",
    "rms_error_tail_max": "largest RMS tracking error over the second half of the run",
    "control_effort_total": "sum over followers of integral |u_i| dt",
}
"""The summary columns of :func:`sweep`: each aggregates the per-follower summary
(:meth:`etsmc.Result.summary`) of one run over its followers."""

_SCHEMA: dict[str, pl.DataType] = {
    "events_total": pl.UInt64(),
    **{name: pl.Float64() for name in METRICS if name != "events_total"},
}

_CHUNKS = 64
"""Default number of chunks when the runs are split (an executor, or a progress bar)."""


def grid(axes: Mapping[str, Iterable[Any]] | None = None, /, **kw: Iterable[Any]) -> list[dict[str, Any]]:
    """The cartesian product of override values, as a list of override dicts.

    Keys as :meth:`Scenario.with_overrides` takes them (``dt``, ``controller.K``,
    ``trigger.c0``; as keywords ``__`` stands for the dot). The last key varies
    fastest, as in :func:`itertools.product`.

    Examples
    --------
    >>> grid({"controller.K": [5, 10]}, dt=[1e-3, 1e-4])
    [{'controller.K': 5, 'dt': 0.001}, {'controller.K': 5, 'dt': 0.0001}, {'controller.K': 10, 'dt': 0.001}, {'controller.K': 10, 'dt': 0.0001}]
    >>> grid()
    [{}]
    """
    if axes is not None and not isinstance(axes, Mapping):
        raise config_error("axes", f"axes: expected a dict of key: [values], got {type(axes).__name__}")
    items = {**(axes or {}), **{k.replace("__", "."): v for k, v in kw.items()}}
    for key, values in items.items():
        if not isinstance(key, str):
            raise config_error("axes", f"axes: keys are strings (override paths), got {key!r:.60}")
        if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
            raise config_error(key, f"{key}: expected a list of values, got {type(values).__name__} {values!r:.60}")
    keys = list(items)
    lists = []
    for key in keys:
        try:
            lists.append(list(items[key]))
        except TypeError:  # e.g. a 0-d numpy array
            raise config_error(key, f"{key}: expected a list of values, got {items[key]!r:.60}") from None
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*lists)]


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Sub-tables as dotted keys (``[grid.trigger] c0 = ...`` is ``trigger.c0``), except
    a trigger table with a ``rule``: it replaces the whole trigger, as a follower's own
    trigger table with a ``rule`` does in a scenario file."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping) and path.endswith("trigger") and isinstance(value.get("rule"), list):
            raise config_error(
                f"{path}.rule",
                f"{path}.rule: a rule is not swept key by key (each rule takes its own parameters): "
                f"list whole triggers, {path} = [{{rule = \"periodic\", h = 0.01}}, {{rule = \"static\", c0 = 0.1}}]",
            )
        if isinstance(value, Mapping) and not (path.endswith("trigger") and "rule" in value):
            out.update(_flatten(value, path))
        else:
            out[path] = value
    return out


def load_grid(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The override sets of a sweep file (TOML), for :func:`sweep`.

    Either a table ``[grid]`` of ``key = [values, ...]``, run as its cartesian product,
    or an array of tables ``[[runs]]``, one per run. Keys as
    :meth:`Scenario.with_overrides` takes them; sub-tables name dotted keys
    (``[grid.trigger]`` with ``c0 = [...]`` is ``trigger.c0``), and a key with a dot or
    brackets can be quoted (``"followers[2].x0" = [1.0, 2.0]``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "grid.toml"
    >>> _ = p.write_text('[grid]\\ndt = [1e-3, 5e-4]\\n[grid.controller]\\nK = [5.0, 15.0]\\n')
    >>> load_grid(p)[:2]
    [{'dt': 0.001, 'controller.K': 5.0}, {'dt': 0.001, 'controller.K': 15.0}]
    """
    data = _toml.load(path)
    unknown = sorted(set(data) - {"grid", "runs"})
    if unknown or len(data) != 1:
        what = f"unknown key {unknown[0]!r}" if unknown else ("both" if data else "neither")
        raise config_error(
            unknown[0] if unknown else None,
            f"{os.fspath(path)}: {what}; a sweep file has either a table [grid] or an array [[runs]]",
        )
    if "grid" in data:
        if not isinstance(data["grid"], Mapping):
            raise config_error("grid", f"{os.fspath(path)}: grid must be a table [grid] of key = [values]")
        return grid(_flatten(data["grid"]))
    runs = data["runs"]
    if not isinstance(runs, list) or not all(isinstance(r, Mapping) for r in runs):
        raise config_error("runs", f"{os.fspath(path)}: runs must be an array of tables [[runs]]")
    return [_flatten(r) for r in runs]


def _run_chunk(scenario: Scenario, runs: list[list[tuple[str, Any]]]) -> tuple[list[Any], bool]:
    """Runs one chunk sequentially (one thread); the function shipped to executors (the
    scenario pickles by its fields and is checked again where it lands)."""
    from etsmc import _etsmc

    try:
        data, prior = scenario._source
        return _etsmc.sweep(data, runs, base=prior, threads=1)
    except KeyboardInterrupt as err:  # interrupted inside a worker: keep what it finished
        partial = getattr(err, "partial", None)
        if partial is None:
            raise
        return partial


def _is_dask(executor: Any) -> bool:
    # A dask.distributed.Client has gather() and scheduler_info(); an Executor has neither.
    return callable(getattr(executor, "gather", None)) and callable(getattr(executor, "scheduler_info", None))


def _chunks(n: int, chunk_size: int | None) -> list[range]:
    size = max(1, math.ceil(n / _CHUNKS)) if chunk_size is None else chunk_size
    return [range(start, min(start + size, n)) for start in range(0, n, size)]


class _Progress:
    """A tqdm bar over the runs, advanced chunk by chunk (or nothing)."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, unit="run", desc="sweep")

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _execute(
    scenario: Scenario,
    source: Any,
    descs: list[list[tuple[str, Any]]],
    executor: Any,
    threads: int | None,
    chunk_size: int | None,
    progress: _Progress,
) -> tuple[list[Any], bool]:
    """The compiled module's answer for every run (its overrides as ``(key, value)``
    pairs), in order: summary columns, an error message or None (not run); and whether
    the sweep was interrupted."""
    from etsmc import _etsmc

    out: list[Any] = [None] * len(descs)
    if not descs:
        return out, False
    if executor is None and chunk_size is None and progress.bar is None:
        chunks = [range(len(descs))]
    else:
        chunks = _chunks(len(descs), chunk_size)
    if executor is None:
        for chunk in chunks:
            try:
                results, interrupted = _etsmc.sweep(
                    source[0], [descs[i] for i in chunk], base=source[1], threads=threads
                )
            except KeyboardInterrupt as err:
                results, interrupted = getattr(err, "partial", ([None] * len(chunk), True))
            out[chunk.start : chunk.stop] = results
            progress.update(len(chunk))
            if interrupted:
                return out, True
        return out, False
    submit = executor.submit
    futures = {}
    for chunk in chunks:
        payload = [descs[i] for i in chunk]
        if _is_dask(executor):
            future = submit(_run_chunk, scenario, payload, pure=False)
        else:
            future = submit(_run_chunk, scenario, payload)
        futures[future] = chunk
    interrupted = False
    try:
        # Poll instead of blocking in as_completed(): a blocked wait would hold Ctrl-C back
        # until a chunk finishes; a short sleep lets the signal through at once.
        pending = dict(futures)
        while pending:
            done = [f for f in pending if f.done()]
            if not done:
                time.sleep(0.02)
                continue
            for future in done:
                chunk = pending.pop(future)
                results, stopped = future.result()
                out[chunk.start : chunk.stop] = results
                interrupted |= stopped
                progress.update(len(chunk))
    except KeyboardInterrupt:
        for future, chunk in futures.items():
            future.cancel()
        # Keep the chunks that finished (their results are in `out` or in their future).
        for future, chunk in futures.items():
            if future.done() and not future.cancelled() and out[chunk.start] is None:
                try:
                    out[chunk.start : chunk.stop] = future.result(timeout=0)[0]
                except BaseException:  # noqa: BLE001 - a chunk lost to the interrupt
                    pass
        interrupted = True
    return out, interrupted


def _column(name: str, values: list[Any]) -> pl.Series:
    """An override column: booleans, integers (64-bit), numbers or strings as they are;
    lists of numbers (an ``x0``, an offset) as a list column of floats; anything else as
    its text. A number that has no float (``10**400``) is null; that run's error names
    it."""
    name = _utf8(name)
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        return pl.Series(name, values, dtype=pl.Boolean)
    if all(isinstance(v, numbers.Integral) and not isinstance(v, bool) and -(2**63) <= v < 2**63 for v in present):
        return pl.Series(name, values, dtype=pl.Int64)
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in present):
        return pl.Series(name, [_as_float(v) for v in values], dtype=pl.Float64)
    if all(isinstance(v, str) for v in present):
        return pl.Series(name, [None if v is None else _utf8(v) for v in values], dtype=pl.String)
    if present and all(_numbers(v) for v in present):
        rows = [None if v is None else [_as_float(x) for x in np.asarray(v).ravel().tolist()] for v in values]
        return pl.Series(name, rows, dtype=pl.List(pl.Float64))
    return pl.Series(name, [None if v is None else _utf8(str(v)) for v in values], dtype=pl.String)


def _numbers(v: Any) -> bool:
    """A list, tuple or numpy array of real numbers (booleans are not)."""
    if isinstance(v, np.ndarray):
        return v.dtype.kind in "iuf"
    return isinstance(v, (list, tuple)) and all(
        isinstance(x, numbers.Real) and not isinstance(x, bool) for x in v
    )


def _utf8(text: str) -> str:
    """``text``, with what UTF-8 cannot hold (a lone surrogate) escaped: a polars string
    column takes UTF-8 only, and one bad value must not lose the sweep's frame."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return text.encode("utf-8", "backslashreplace").decode("utf-8")
    return text


def _as_float(v: Any) -> float | None:
    try:
        return None if v is None else float(v)
    except (OverflowError, ValueError):
        return None


def _flat_overrides(o: Mapping[str, Any]) -> dict[str, Any]:
    """One run's overrides as flat columns: a table (``trigger = {rule, h}``, a
    Trigger) gives one column per key (``trigger.rule``, ``trigger.h``)."""
    out: dict[str, Any] = {}
    for key, value in _override_items(o, {}):
        if isinstance(value, Mapping):
            out.update(_flatten(value, key))
        else:
            out[key] = value
    return out


def _metrics(results: list[Any]) -> pl.DataFrame:
    """One row per entry of ``results`` (summary columns, or anything else: nulls)."""
    ok = [k for k, r in enumerate(results) if isinstance(r, Mapping)]
    long = pl.DataFrame(
        {
            "run": np.repeat(np.asarray(ok, dtype=np.int64), [len(results[k]["agent"]) for k in ok]),
            **{
                name: np.concatenate([np.asarray(results[k][name], dtype=dtype) for k in ok])
                if ok
                else np.empty(0, dtype=dtype)
                for name, dtype in (
                    ("events", np.uint64),
                    ("events_per_step", np.float64),
                    ("iet_min", np.float64),
                    ("iet_max", np.float64),
                    ("settling_time", np.float64),
                    ("final_error", np.float64),
                    ("rms_error", np.float64),
                    ("rms_error_tail", np.float64),
                    ("control_effort", np.float64),
                )
            },
        }
    ).with_columns(pl.col(pl.Float64).fill_nan(None))
    agg = long.group_by("run").agg(
        pl.col("events").sum().alias("events_total"),
        pl.col("events_per_step").mean().alias("events_per_step_mean"),
        pl.col("iet_min").min(),
        pl.col("iet_max").max(),
        pl.when(pl.col("settling_time").null_count() == 0)
        .then(pl.col("settling_time").max())
        .alias("settling_time_max"),
        pl.col("final_error").max().alias("final_error_max"),
        pl.col("rms_error").max().alias("rms_error_max"),
        pl.col("rms_error_tail").max().alias("rms_error_tail_max"),
        pl.col("control_effort").sum().alias("control_effort_total"),
    )
    runs = pl.DataFrame({"run": np.arange(len(results), dtype=np.int64)})
    return runs.join(agg, on="run", how="left").sort("run").drop("run").cast(_SCHEMA)


def _frame(overrides: Sequence[Mapping[str, Any]], results: list[Any], errors: list[str | None]) -> pl.DataFrame:
    overrides = [_flat_overrides(o) for o in overrides]
    keys = list(dict.fromkeys(k for o in overrides for k in o))
    return pl.DataFrame(
        [
            pl.Series("run", np.arange(len(overrides), dtype=np.uint32)),
            *(_column(k, [o.get(k) for o in overrides]) for k in keys),
            *_metrics(results).get_columns(),
            pl.Series("error", errors, dtype=pl.String),
        ]
    )


def sweep(
    scenario: Scenario,
    overrides: Sequence[Mapping[str, Any]] | Mapping[str, Iterable[Any]],
    *,
    executor: Any = None,
    progress: bool = False,
    threads: int | None = None,
    chunk_size: int | None = None,
) -> pl.DataFrame:
    """Runs ``scenario`` once per set of overrides; one row of summary metrics per run.

    Every run records its summary only (``record = "summary"``, O(N) memory). Runs
    whose overrides change only numbers (gains, triggers, initial states, offsets, the
    graph, ``t_end``) share a model and are stepped together in windows of up to 16
    runs, the same agent of every run a lane of one program (README, Performance: "Sweeps:
    runs as lanes"); each run gives the same numbers as :func:`etsmc.simulate` of it alone. An
    interrupted sweep keeps the windows finished before it.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; anything else is a ``TypeError`` (the one argument whose
        wrong kind is not a :class:`~etsmc.ConfigError`).
    overrides : list of dict, or dict of lists
        One dict per run, with keys as :meth:`Scenario.with_overrides` takes them
        (``dt``, ``controller.K``, ``trigger.c0``, ``followers[2].x0``); or a grid
        ``{key: [values, ...]}``, run as its cartesian product (:func:`grid`).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        None [default]: every run in one call of the compiled module, parallel over
        runs on ``threads`` threads. Otherwise the runs are split into chunks and each
        chunk is submitted as one task, which runs its runs one after another on one
        thread; the results are gathered in order. A ``Client`` is recognised by its
        ``gather`` and ``scheduler_info`` methods (dask is never imported otherwise).
    progress : bool
        Show a tqdm progress bar (needs ``tqdm``), advanced chunk by chunk.
    threads : int, optional
        Threads of the in-process sweep (None: all cores); unused with an executor.
    chunk_size : int, optional
        Runs per chunk [``ceil(runs / 64)`` when the runs are split: with an executor
        or a progress bar; otherwise one chunk].

    Returns
    -------
    polars.DataFrame
        One row per run in the order of ``overrides``: ``run`` (u32, 0-based), one
        column per override key (numbers, strings and booleans as given, lists of
        numbers as a list column of floats, other values as their text; null where a run
        does not set that key), the metrics of
        :data:`METRICS` (null for a failed run), and ``error``: null, or the message of
        a run that failed (an invalid override, a non-finite state); the other runs
        are kept.

    Raises
    ------
    TypeError
        ``scenario`` is not a :class:`Scenario`.
    ConfigError
        An argument other than ``scenario`` is of the wrong kind (``.field`` names it:
        ``overrides``, ``overrides[k]``, ``chunk_size``, ``progress``, ``threads``), or
        an override key is not a string. An unknown key or a bad value is not
        raised: it is that run's ``error``, and the other runs are kept.
    KeyboardInterrupt
        On Ctrl-C; its ``partial`` attribute is the frame of the runs that finished
        (failed runs included), in the same schema.

    Examples
    --------
    >>> import etsmc
    >>> from etsmc import presets
    >>> base = presets.sinha2017(dt=1e-3, t_end=1.0)
    >>> frame = etsmc.sweep(base, {"controller.K": [5.0, 15.0], "trigger.c0": [1e-4, 1e-2]})
    >>> frame.select("run", "controller.K", "trigger.c0", "error").rows()[:2]
    [(0, 5.0, 0.0001, None), (1, 5.0, 0.01, None)]
    >>> etsmc.sweep(base, [{"dt": 2.0}])["error"][0]
    'simulation.dt: ...'
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"sweep() takes a Scenario, got {type(scenario).__name__}")
    if isinstance(overrides, Mapping):
        for key in overrides:
            if not isinstance(key, str):
                raise config_error("overrides", f"overrides: keys are strings such as 'controller.K', got {key!r:.60}")
        try:
            overrides = grid(overrides)
        except ConfigError as err:  # a value that is not a list: named as the sweep's argument
            raise config_error(
                getattr(err, "field", None) or "overrides",
                f"{err} (a dict of overrides is a grid of key: [values]; one run is a list of one dict, [{{key: value}}])",
            ) from None
    if isinstance(overrides, (str, bytes)) or not isinstance(overrides, Iterable):
        raise config_error(
            "overrides", f"overrides: expected a list of dicts or a dict of lists, got {type(overrides).__name__}"
        )
    try:
        overrides = list(overrides)
    except TypeError:  # iterable in name only (a 0-d numpy array)
        raise config_error("overrides", f"overrides: expected a list of dicts, got {overrides!r:.60}") from None
    for k, o in enumerate(overrides):
        if not isinstance(o, Mapping):
            field = f"overrides[{k}]"
            raise config_error(field, f"{field}: expected a dict of overrides, got {type(o).__name__}")
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) or chunk_size < 1
    ):
        raise config_error("chunk_size", f"chunk_size: expected an integer >= 1 or None, got {chunk_size!r:.60}")
    chunk_size = None if chunk_size is None else int(chunk_size)
    if not isinstance(progress, (bool, np.bool_)):
        raise config_error("progress", f"progress: expected True or False, got {progress!r:.60}")
    runs = [_override_items(o, {}) for o in overrides]
    source = scenario._source
    bar = _Progress(progress, len(runs))
    try:
        results, interrupted = _execute(scenario, source, runs, executor, threads, chunk_size, bar)
    finally:
        bar.close()
    errors: list[str | None] = [r if isinstance(r, str) else None for r in results]
    frame = _frame(overrides, results, errors)
    if interrupted:
        done = [r is not None or e is not None for r, e in zip(results, errors, strict=True)]
        err = KeyboardInterrupt(f"sweep interrupted: {sum(done)} of {len(done)} runs finished")
        err.partial = frame.filter(pl.Series(done))  # type: ignore[attr-defined]
        raise err
    return frame
