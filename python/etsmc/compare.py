"""A trigger study: which trigger saves the most updates for the accuracy I need?

:func:`compare_triggers` sweeps each trigger family (:data:`FAMILIES`; the rules are
documented on :class:`etsmc.Trigger`) over a grid of its parameters on any scenario --
the paper's example (:func:`etsmc.presets.sinha2017`) by default -- and returns one
row per run: total events against the tail RMS tracking error. :func:`pareto_front`
marks the runs that no other run of the same family beats on both, and
:func:`plot_compare` draws every family's runs and front with the paper's own rule
marked.

Choices
-------
- On the paper's example, law ``cancel`` by default: the printed law (``paper``) does
  not cancel the drift, so its tracking error stays near 1e-2 whatever the trigger does
  and the study would compare the law, not the triggers. Under ``cancel`` the held
  control is the only source of error. ``law="paper"`` runs the study under the printed
  law. A scenario you give keeps its own law unless ``law`` is given.
- The default grids (:func:`default_grids`) depend on the step: ``periodic`` takes
  periods of 1, 2, 5, ..., 1000 steps (up to ``t_end``); the other families' thresholds
  are levels of the signal and do not.
- Signal: one for every family, the scenario's own trigger's (``trigger.signal``):
  the tracking error ``e_i`` on the paper's example (the paper's choice, and what
  ``rms_error_tail`` measures), ``sigma`` on a scenario of the ``local`` law, whose
  unpinned followers do not know the leader's state (:func:`etsmc.generators.swarm`);
  ``signal=`` (``etsmc compare-triggers --signal``) overrides it. A signal the law
  cannot use is a :class:`~etsmc.ConfigError` naming the field before any run (the
  scenario's check, docs/scenario.md). The mode is the family's whatever the signal:
  the level for ``sinha2017`` (eq. 27 as printed) and ``static`` (a dead band
  ``|s| >= c0``: with the gap, ``static`` would be ``decaying`` with ``c1 = 0``); the
  gap since the last event for ``relative``, ``decaying`` and ``dynamic`` (the only
  mode they take); ``periodic`` ignores the signal.
- The paper's rule is ``sinha2017`` with the paper's numbers (``g1 = g2 = 0.8,
  c0 = 1e-4, c1 = 0.2499, beta = 1``) on the tracking error, a point of the default
  grid (no run is marked ``paper`` when the signal is ``sigma``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import polars as pl

from etsmc import presets
from etsmc import _etsmc
from etsmc._etsmc import PAPER
from etsmc.errors import ConfigError, config_error
from etsmc.scenario import Scenario, Trigger
from etsmc.sweeps import grid, sweep
from etsmc.table import FollowerTable

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_GRIDS", "FAMILIES", "PAPER_RULE", "PLOT_COLUMNS", "base_scenario", "compare_triggers", "default_grids",
    "family_table", "pareto_front", "plot_compare",
]  # fmt: skip

FAMILIES: tuple[str, ...] = tuple(_etsmc.RULES)
"""The trigger families (the rules of :class:`etsmc.Trigger`, the reader's list), in the
study's order."""

PAPER_RULE: dict[str, float] = {key: PAPER[key] for key in ("g1", "g2", "c0", "c1", "beta")}
"""The parameters of eq. (27) in the paper's example."""

DEFAULT_GRIDS: dict[str, dict[str, list[float]]] = {
    # The paper's rule (PAPER_RULE) is a point of this grid.
    "sinha2017": {"g1": [PAPER_RULE["g1"]], "g2": [PAPER_RULE["g2"]],
                  "c0": [PAPER_RULE["c0"], 1e-3, 3e-3, 1e-2, 3e-2, 1e-1],
                  "c1": [0.0, PAPER_RULE["c1"], 1.0], "beta": [PAPER_RULE["beta"]]},
    "periodic": {"h": [1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 0.1, 0.2, 0.5, 1.0]},
    "static": {"c0": [1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0]},
    "relative": {"delta": [0.05, 0.1, 0.2, 0.5, 0.9], "c0": [1e-4, 1e-3, 1e-2]},
    "decaying": {"c0": [1e-4, 1e-3, 1e-2, 1e-1], "c1": [0.1, 1.0, 5.0], "beta": [0.5, 2.0]},
    "dynamic": {"delta": [0.1, 0.3, 0.9], "lambda": [0.1, 1.0, 10.0], "theta": [1.0, 10.0, 100.0]},
}  # fmt: skip
"""The default parameter grid of each family (cartesian products) at ``dt = 1e-3``
(:func:`default_grids` of ``1e-3``): 104 runs, about 2.5 s on two cores at
``dt = 1e-3, T = 10``."""

#: Periods of the default ``periodic`` grid, in steps.
_PERIOD_STEPS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)


def default_grids(dt: float, t_end: float | None = None) -> dict[str, dict[str, list[float]]]:
    """The default parameter grids for a step ``dt``: :data:`DEFAULT_GRIDS` with the
    ``periodic`` periods ``h`` = 1, 2, 5, 10, ..., 1000 steps (those up to ``t_end``,
    when given).

    Examples
    --------
    >>> default_grids(1e-2, t_end=1.0)["periodic"]
    {'h': [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]}
    >>> default_grids(1e-3) == DEFAULT_GRIDS
    True
    """
    grids = {family: {k: list(v) for k, v in g.items()} for family, g in DEFAULT_GRIDS.items()}
    periods = [dt * m for m in _PERIOD_STEPS]
    grids["periodic"] = {"h": [h for h in periods if t_end is None or h <= t_end * (1 + 1e-12)] or periods[:1]}
    return grids


def base_scenario(
    scenario: Scenario | None = None,
    *,
    dt: float | None = None,
    t_end: float | None = None,
    law: str | None = None,
    case: str = "nominal",
) -> Scenario:
    """The scenario :func:`compare_triggers` runs every trigger on: ``scenario`` (or the
    paper's example, case ``case``, at ``dt = 1e-3``, ``t_end = 10``, law ``cancel``)
    with ``dt``, ``t_end`` and ``law`` replaced where given.

    Examples
    --------
    >>> s = base_scenario(dt=1e-2, t_end=2.0)
    >>> s.dt, s.t_end, s.controller.law
    (0.01, 2.0, 'cancel')
    """
    if scenario is None:
        scenario = presets.sinha2017(case, dt=1e-3 if dt is None else dt, t_end=10.0 if t_end is None else t_end)
        law = "cancel" if law is None else law
    elif not isinstance(scenario, Scenario):
        raise config_error("scenario", f"scenario: expected an etsmc.Scenario, got {type(scenario).__name__}")
    own = [k for k, f in enumerate(_follower_triggers(scenario)) if f is not None]
    if own:
        # Named as the scenario's check names them (docs/scenario.md): followers 1..N,
        # the kinds of a table from 0.
        field = (
            f"followers.kinds[{own[0]}].trigger"
            if isinstance(scenario.followers, FollowerTable)
            else f"followers[{own[0] + 1}].trigger"
        )
        raise config_error(
            field,
            f"{field}: compare_triggers sets one trigger for every follower; this scenario "
            "gives some followers their own (remove them to compare the families)",
        )
    changes: dict[str, Any] = {}
    if dt is not None:
        changes["dt"] = dt
    if t_end is not None:
        changes["t_end"] = t_end
    if law is not None:
        changes["controller.law"] = law
    return scenario.with_overrides(changes) if changes else scenario


def _follower_triggers(scenario: Scenario) -> list[Trigger | None]:
    if isinstance(scenario.followers, FollowerTable):
        return [k.trigger for k in scenario.followers.kinds]
    return [f.trigger for f in scenario.followers]

X, Y = "events_total", "rms_error_tail_max"
"""The two costs of the study, both minimized."""


def pareto_front(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> np.ndarray:
    """The non-dominated points when both ``x`` and ``y`` are minimized.

    Point k is dominated when another point is ``<=`` in both coordinates and ``<`` in
    one. Points with a null or NaN coordinate are never on the front. O(n log n).

    Examples
    --------
    >>> pareto_front([1, 2, 3, 2], [3.0, 1.0, 0.5, 2.0]).tolist()
    [True, True, True, False]
    """
    xs = np.array([math.nan if v is None else v for v in x], dtype=float)
    ys = np.array([math.nan if v is None else v for v in y], dtype=float)
    out = np.zeros(xs.size, dtype=bool)
    valid = np.flatnonzero(~(np.isnan(xs) | np.isnan(ys)))
    order = valid[np.lexsort((ys[valid], xs[valid]))]  # by x, then y
    best = math.inf  # smallest y among points of strictly smaller x
    k = 0
    while k < order.size:
        same = k
        while same < order.size and xs[order[same]] == xs[order[k]]:
            same += 1
        group = order[k:same]
        low = ys[group[0]]  # the group's smallest y (sorted)
        if low < best:
            out[group[ys[group] == low]] = True
            best = low
        k = same
    return out


def _trigger(family: str, params: Mapping[str, float], signal: str) -> Trigger:
    # No mode: each rule's own (the reader's default for it).
    return Trigger(rule=family, params=dict(params), signal=signal)


def compare_triggers(
    scenario: Scenario | None = None,
    triggers: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    *,
    dt: float | None = None,
    t_end: float | None = None,
    law: str | None = None,
    case: str = "nominal",
    grids: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    signal: str | None = None,
    executor: Any = None,
    threads: int | None = None,
    progress: bool = False,
) -> pl.DataFrame:
    """Sweeps every trigger family over its parameter grid on ``scenario`` (by default
    the paper's example).

    Parameters
    ----------
    scenario : Scenario, optional
        The scenario every run starts from (its trigger is replaced; followers with a
        trigger of their own are refused). Default: :func:`etsmc.presets.sinha2017`
        of ``case`` at ``dt = 1e-3``, ``t_end = 10``, law ``cancel``
        (:func:`base_scenario`).
    triggers : mapping, optional
        ``{family: {parameter: [values]}}``, each run as a cartesian product; only the
        families given are run. Default: :func:`default_grids` of the scenario's
        ``dt`` and ``t_end``. ``grids`` is the same argument by its former name.
    dt, t_end : float, optional
        Step and final time of every run (default: the scenario's).
    law : str, optional
        ``cancel``, ``paper`` or ``local`` (default: the scenario's; ``cancel`` for the
        paper's example, see the module's notes).
    case : str
        A case of :func:`etsmc.presets.sinha2017` [nominal], without ``scenario``.
    signal : {"tracking", "sigma"}, optional
        The signal every trigger watches (default: the scenario's ``trigger.signal``;
        ``tracking``, the paper's, for the paper's example). Each family keeps its mode
        (module notes). The ``local`` law takes ``tracking`` only when every follower is
        pinned: a signal the scenario's law cannot use is a
        :class:`~etsmc.ConfigError` naming the field, before any run.
    executor, threads, progress
        As for :func:`etsmc.sweep` (all runs are one sweep).

    Returns
    -------
    polars.DataFrame
        One row per run: ``family``, ``label`` (the parameters as text), one column
        per parameter of any family (null where the family has none of that name),
        ``paper`` (True for eq. 27 with the paper's numbers on the tracking error),
        the metrics of :data:`etsmc.sweeps.METRICS`, ``error``, and ``pareto``: the
        run is on its family's front of (``events_total``, ``rms_error_tail_max``).

    Examples
    --------
    >>> frame = compare_triggers(dt=1e-3, t_end=1.0, grids={"periodic": {"h": [1e-3, 1e-2]}})
    >>> frame.select("family", "h", "events_total", "pareto").rows()
    [('periodic', 0.001, 4004, True), ('periodic', 0.01, 404, True)]
    """
    if triggers is not None and grids is not None:
        raise config_error("grids", "grids: give triggers or grids (the same argument), not both")
    grids = triggers if triggers is not None else grids
    name = "triggers" if triggers is not None else "grids"
    base = base_scenario(scenario, dt=dt, t_end=t_end, law=law, case=case)
    grids = default_grids(base.dt, base.t_end) if grids is None else grids
    if not isinstance(grids, Mapping):
        raise config_error(name, f"{name}: expected {{family: {{parameter: [values]}}}}, got {type(grids).__name__}")
    for family, axes in grids.items():
        if family not in FAMILIES:
            raise config_error(name, f"{name}: unknown trigger family {family!r:.60}; expected one of {list(FAMILIES)}")
        if not isinstance(axes, Mapping):
            raise config_error(name, f"{name}: {family}: expected {{parameter: [values]}}, got {type(axes).__name__}")
        for param, values in axes.items():
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, (Sequence, np.ndarray)):
                raise config_error(name, f"{name}: {family}.{param}: expected a list of numbers, got {values!r:.60}")
            for v in np.asarray(values, dtype=object).reshape(-1).tolist():
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not -1e308 <= v <= 1e308:
                    raise config_error(name, f"{name}: {family}.{param}: expected finite numbers, got {v!r:.60}")
    runs = [(family, params) for family in FAMILIES if family in grids for params in grid(grids[family])]
    signal = base.trigger.signal if signal is None else signal
    paper = signal == "tracking"  # eq. (27) watches the tracking error
    triggers_of_runs = [_trigger(f, p, signal) for f, p in runs]
    if triggers_of_runs:
        # The scenario's check of the signal against the law, once, before any run; any
        # other fault of this trigger (a parameter of the grid) is its run's error.
        try:
            base.with_overrides({"trigger": triggers_of_runs[0]})
        except ConfigError as err:
            if "signal" in (getattr(err, "path", None) or ()):
                raise
    frame = sweep(
        base,
        [{"trigger": t} for t in triggers_of_runs],
        executor=executor,
        threads=threads,
        progress=progress,
    ).select(pl.exclude("run", "^trigger\\..*$"))
    names = list(dict.fromkeys(name for _, p in runs for name in p))
    columns = [
        pl.Series("family", [f for f, _ in runs], dtype=pl.String),
        pl.Series("label", [", ".join(f"{k}={v:g}" for k, v in p.items()) for _, p in runs], dtype=pl.String),
        *(pl.Series(name, [p.get(name) for _, p in runs], dtype=pl.Float64) for name in names),
        pl.Series("paper", [paper and f == "sinha2017" and dict(p) == PAPER_RULE for f, p in runs], dtype=pl.Boolean),
    ]
    out = pl.concat([pl.DataFrame(columns), frame], how="horizontal")
    front = np.zeros(out.height, dtype=bool)
    for family in out["family"].unique(maintain_order=True):
        rows = np.flatnonzero((out["family"] == family).to_numpy())
        sub = out[rows]
        front[rows] = pareto_front(sub[X].to_list(), sub[Y].to_list())
    return out.with_columns(pl.Series("pareto", front))


def family_table(frame: pl.DataFrame) -> pl.DataFrame:
    """One row per family of a :func:`compare_triggers` frame: its runs, the size of its
    Pareto front, and the front's two ends (fewest events; least error); then the
    paper's rule as a row of its own.

    Examples
    --------
    >>> frame = compare_triggers(dt=1e-3, t_end=1.0, grids={"periodic": {"h": [1e-3, 1e-2]}})
    >>> family_table(frame).select("family", "runs", "front", "fewest_events").rows()
    [('periodic', 2, 2, 404)]
    """
    front = frame.filter(pl.col("pareto"))
    rows = []
    for family in frame["family"].unique(maintain_order=True):
        f = front.filter(pl.col("family") == family)
        few = f.sort(X, Y).head(1)
        best = f.sort(Y, X).head(1)
        rows.append({
            "family": family,
            "runs": int((frame["family"] == family).sum()),
            "front": f.height,
            "fewest_events": few[X].item() if f.height else None,
            "its_error": few[Y].item() if f.height else None,
            "least_error": best[Y].item() if f.height else None,
            "its_events": best[X].item() if f.height else None,
        })  # fmt: skip
    for p in frame.filter(pl.col("paper")).iter_rows(named=True):
        rows.append({"family": "eq. (27), paper's numbers", "runs": 1, "front": int(p["pareto"]),
                     "fewest_events": p[X], "its_error": p[Y], "least_error": p[Y], "its_events": p[X]})  # fmt: skip
    schema = {"family": pl.String, "runs": pl.Int64, "front": pl.Int64, "fewest_events": pl.UInt64,
              "its_error": pl.Float64, "least_error": pl.Float64, "its_events": pl.UInt64}  # fmt: skip
    return pl.DataFrame(rows, schema=schema)


PLOT_COLUMNS: dict[str, str] = {
    X: "required: total events of all followers (x axis, log)",
    Y: "required: tail RMS tracking error of the worst follower (y axis, log)",
    "family": "optional: the group of the run (one colour and front each; without it, one group)",
    "error": "optional: null for a run that worked (other runs are not drawn)",
    "pareto": "optional: the run is on its group's front (computed with pareto_front when absent)",
    "paper": "optional: True for the run drawn as a star (the paper's rule)",
}
"""The columns :func:`plot_compare` reads: those of :func:`compare_triggers`, and of an
:func:`etsmc.sweep` frame (``events_total``, ``rms_error_tail_max``, ``error``)."""


def plot_compare(
    frame: pl.DataFrame, *, path: str | os.PathLike[str] | None = None, ax: Axes | None = None, title: str | None = None
) -> Figure:
    """Total events against tail RMS error, one colour per family, each family's Pareto
    front as a step line and the paper's rule as a star (log-log axes).

    ``frame`` is the output of :func:`compare_triggers`, or any frame with the columns
    of :data:`PLOT_COLUMNS`: ``events_total`` and ``rms_error_tail_max`` (required;
    e.g. an :func:`etsmc.sweep` frame), and optionally ``family`` (groups; without it
    all runs are one group), ``error`` (only runs where it is null are drawn),
    ``pareto`` (computed per group when absent) and ``paper`` (the runs drawn as a
    star). A missing required column is a :class:`~etsmc.ConfigError` naming it. Draws
    on ``ax`` or a new Figure (not registered with pyplot), saves to ``path`` when
    given and returns the Figure; matplotlib is imported here.
    """
    if not isinstance(frame, pl.DataFrame):
        raise config_error("frame", f"frame: expected a polars DataFrame, got {type(frame).__name__}")
    missing = [c for c in (X, Y) if c not in frame.columns]
    if missing:
        raise config_error(
            "frame",
            f"frame: missing column(s) {', '.join(map(repr, missing))}; plot_compare needs {X!r} and {Y!r} "
            f"(as compare_triggers and etsmc.sweep give them), got {frame.columns}",
        )
    from matplotlib.figure import Figure

    if ax is None:
        fig = Figure(figsize=(8, 5.5), layout="constrained")
        ax = fig.subplots()
    else:
        fig = ax.figure
    if "family" not in frame.columns:
        frame = frame.with_columns(pl.lit("runs").alias("family"))
    valid = pl.col(X).is_not_null() & pl.col(Y).is_not_null()
    ok = frame.filter(pl.col("error").is_null() & valid if "error" in frame.columns else valid)
    if "pareto" not in ok.columns:
        front = np.zeros(ok.height, dtype=bool)
        for family in ok["family"].unique(maintain_order=True):
            rows = np.flatnonzero((ok["family"] == family).to_numpy())
            front[rows] = pareto_front(ok[rows][X].to_list(), ok[rows][Y].to_list())
        ok = ok.with_columns(pl.Series("pareto", front))
    present = ok["family"].unique(maintain_order=True).to_list()
    order = [f for f in FAMILIES if f in present] + [f for f in present if f not in FAMILIES]
    for k, family in enumerate(order):
        rows = ok.filter(pl.col("family") == family)
        colour = f"C{k}"
        ax.scatter(rows[X], rows[Y], s=14, color=colour, alpha=0.45, linewidths=0)
        front = rows.filter(pl.col("pareto")).sort(X, Y)
        ax.step(front[X], front[Y], where="post", color=colour, marker="o", markersize=4, label=family)
    paper = ok.filter(pl.col("paper")) if "paper" in ok.columns else ok.clear()
    if paper.height:
        ax.scatter(paper[X], paper[Y], s=220, marker="*", color="gold", edgecolors="black", zorder=5,
                   label="eq. (27), the paper's numbers")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("updates: events of all followers (initial samples included)")
    ax.set_ylabel("tail RMS tracking error, worst follower (t > T/2)")
    ax.grid(True, which="both", alpha=0.3)
    if ok.height:
        ax.legend(title="family (Pareto front)", fontsize="small")
    else:  # every run failed: an empty plot that says so
        ax.text(0.5, 0.5, "no run finished", transform=ax.transAxes, ha="center", va="center")
    if title:
        ax.set_title(title)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
