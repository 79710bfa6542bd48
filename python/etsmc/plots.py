"""Figures of the paper's section V from a :class:`~etsmc.Result` (opt-in helpers).

matplotlib is imported inside the functions. Each function draws on ``ax`` when
given (a sequence of axes, one per follower, for :func:`plot_inter_event`),
otherwise on a new :class:`matplotlib.figure.Figure` that is not registered with
pyplot (so any backend, including Agg, works and nothing is left open); it saves to
``path`` when given and returns the Figure.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import polars as pl

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from etsmc.result import Result

__all__ = ["plot_errors", "plot_inter_event", "plot_sampling_instants", "plot_states"]

PathLike = str | os.PathLike[str]


def _axes(ax: Any, count: int = 1, *, height: float = 4.0) -> tuple[Figure, list[Axes]]:
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, height if count == 1 else max(height, 1.8 * count)), layout="constrained")
        axes = list(fig.subplots(count, 1, sharex=True, squeeze=False)[:, 0])
        return fig, axes
    if hasattr(ax, "flat"):  # an array of axes from subplots()
        axes = list(ax.flat)
    elif isinstance(ax, Sequence):
        axes = list(ax)
    else:
        axes = [ax]
    if len(axes) != count:
        raise ValueError(f"expected {count} axes, got {len(axes)}")
    return axes[0].figure, axes


def _finish(fig: Figure, path: PathLike | None) -> Figure:
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _trajectory(result: Result) -> pl.DataFrame:
    if result.trajectory is None:
        raise ValueError(f"the result has no trajectory (record = {result.scenario.record!r}); run with record='full'")
    return result.trajectory


def _events(result: Result) -> pl.DataFrame:
    if result.events is None:
        raise ValueError("the result has no event log (record = 'summary'); run with record='full' or 'events'")
    return result.events


def _columns(frame: pl.DataFrame, name: str) -> list[str]:
    return [name] if name in frame.columns else sorted(c for c in frame.columns if c.startswith(f"{name}_"))


def _per_agent(frame: pl.DataFrame, name: str, agents: Sequence[int]) -> list[tuple[int, str, Any, Any]]:
    cols = _columns(frame, name)
    out = []
    for agent in agents:
        rows = frame.filter(pl.col("agent") == agent).sort("t")
        t = rows["t"].to_numpy()
        for col in cols:
            out.append((agent, col, t, rows[col].to_numpy()))
    return out


def _label(agent: int, col: str, multi: bool) -> str:
    who = "leader" if agent == 0 else f"follower {agent}"
    return f"{who} ({col})" if multi else who


def plot_states(result: Result, *, ax: Axes | None = None, path: PathLike | None = None) -> Figure:
    """States of the followers and the leader against time (the paper's figs 2, 9-11, 13, 15).

    Examples
    --------
    >>> from etsmc import presets, simulate
    >>> fig = plot_states(simulate(presets.sinha2017(dt=1e-3, t_end=1.0)))
    >>> len(fig.axes)
    1
    """
    traj = _trajectory(result)
    fig, (axis,) = _axes(ax)
    multi = result.m > 1
    for agent, col, t, x in _per_agent(traj, "x", range(1, result.n + 1)):
        axis.plot(t, x, lw=1.2, label=_label(agent, col, multi))
    for agent, col, t, x in _per_agent(traj, "x", [0]):
        axis.plot(t, x, "k--", lw=1.6, label=_label(agent, col, multi))
    axis.set(xlabel="t [s]", ylabel="x", title="States and the leader")
    axis.legend(loc="best", fontsize="small")
    axis.grid(alpha=0.3)
    return _finish(fig, path)


def plot_errors(result: Result, *, ax: Axes | None = None, path: PathLike | None = None) -> Figure:
    """Tracking errors ``e_i = x_i - x0 - alpha_i`` against time (the paper's fig 3).

    Examples
    --------
    >>> from etsmc import presets, simulate
    >>> fig = plot_errors(simulate(presets.sinha2017(dt=1e-3, t_end=1.0)))
    >>> fig.axes[0].get_ylabel()
    'e'
    """
    traj = _trajectory(result)
    fig, (axis,) = _axes(ax)
    multi = result.m > 1
    for agent, col, t, e in _per_agent(traj, "e", range(1, result.n + 1)):
        axis.plot(t, e, lw=1.2, label=_label(agent, col, multi))
    axis.axhline(0.0, color="k", lw=0.8)
    axis.set(xlabel="t [s]", ylabel="e", title="Tracking errors")
    axis.legend(loc="best", fontsize="small")
    axis.grid(alpha=0.3)
    return _finish(fig, path)


def plot_inter_event(
    result: Result, *, ax: Sequence[Axes] | None = None, path: PathLike | None = None
) -> Figure:
    """Inter-event time against time, one panel per follower (the paper's figs 4-7).

    The step ``dt`` is drawn as a dashed line: points on it are events at
    consecutive solver steps. The y axis is logarithmic.

    Examples
    --------
    >>> from etsmc import presets, simulate
    >>> fig = plot_inter_event(simulate(presets.sinha2017(dt=1e-3, t_end=1.0)))
    >>> len(fig.axes)
    4
    """
    events = _events(result)
    fig, axes = _axes(ax, result.n, height=2.0)
    for agent, axis in enumerate(axes, start=1):
        rows = events.filter((pl.col("agent") == agent) & pl.col("iet").is_not_null()).sort("t")
        axis.plot(rows["t"].to_numpy(), rows["iet"].to_numpy(), ".", ms=2.5, label=f"follower {agent}")
        axis.axhline(result.dt, color="k", ls="--", lw=0.8, label="dt")
        axis.set_yscale("log")
        axis.set(ylabel="iet [s]")
        axis.legend(loc="upper right", fontsize="small")
        axis.grid(alpha=0.3, which="both")
    axes[0].set_title("Inter-event times")
    axes[-1].set_xlabel("t [s]")
    return _finish(fig, path)


def plot_sampling_instants(result: Result, *, ax: Axes | None = None, path: PathLike | None = None) -> Figure:
    """Event instants of every follower as rows of ticks (the paper's figs 8, 12, 14, 16).

    Examples
    --------
    >>> from etsmc import presets, simulate
    >>> fig = plot_sampling_instants(simulate(presets.sinha2017(dt=1e-3, t_end=1.0)))
    >>> [t.get_text() for t in fig.axes[0].get_yticklabels()]
    ['1', '2', '3', '4']
    """
    events = _events(result)
    fig, (axis,) = _axes(ax, height=0.6 * result.n + 1.5)
    agents = list(range(1, result.n + 1))
    instants = [events.filter(pl.col("agent") == a)["t"].to_numpy() for a in agents]
    axis.eventplot(instants, lineoffsets=agents, linelengths=0.7, linewidths=0.5, colors="C0")
    axis.set_yticks(agents, [str(a) for a in agents])
    axis.set_ylim(0.4, result.n + 0.6)
    axis.invert_yaxis()
    axis.set(xlabel="t [s]", ylabel="follower", title="Sampling instants")
    return _finish(fig, path)
