"""Running a scenario: :func:`simulate` and its :class:`Result`."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any, Literal

from etsmc import _memory
from etsmc.scenario import Scenario

if TYPE_CHECKING:
    import polars as pl

__all__ = ["Result", "simulate"]


class Result:
    """What a run produced: its frames (README, Data) and the scenario that made them.

    Attributes
    ----------
    scenario : Scenario
        The scenario as run (with the recording options applied).
    raw : RawResult
        The compiled module's result (the frames are built from it on first use).
    """

    def __init__(self, raw: Any, scenario: Scenario) -> None:
        self.raw = raw
        self.scenario = scenario

    def __repr__(self) -> str:
        return f"<etsmc.Result: N = {self.n}, m = {self.m}, {self.steps} steps of dt = {self.dt:g}>"

    @property
    def m(self) -> int:
        """State dimension."""
        return int(self.raw.m)

    @property
    def n(self) -> int:
        """Number of followers N."""
        return int(self.raw.n)

    @property
    def dt(self) -> float:
        """Step."""
        return float(self.raw.dt)

    @property
    def steps(self) -> int:
        """Number of steps (the grid has ``steps + 1`` times)."""
        return int(self.raw.steps)

    @property
    def zeno(self) -> tuple[int, float, float] | None:
        """A located run that ended at a Zeno follower (``on_zeno = "stop"``):
        ``(agent, t, t_zeno)``, the follower (1..N), when it was found Zeno and its
        events' estimated accumulation time; None otherwise (the summary then has a
        ``t_zeno`` column too)."""
        z = self.raw.zeno
        return None if z is None else (int(z[0]), float(z[1]), float(z[2]))

    @functools.cached_property
    def trajectory(self) -> pl.DataFrame | None:
        """One row per (recorded time, agent): ``t, agent, x, e, sigma, u`` (agent 0 is
        the leader, with null e, sigma, u); None when ``record`` is not ``full``."""
        from etsmc import _frames

        return _frames.trajectory_frame(self.raw)

    @functools.cached_property
    def events(self) -> pl.DataFrame | None:
        """One row per event: ``agent, k, step, t, iet, iet_steps, reason, s, g, u``;
        None when ``record = "summary"``.

        ``step`` is the event's grid index (``t = step * dt``) and ``iet_steps`` the
        inter-event time in steps (both i32, i64 in a run of 2^31 steps or more; ``k``
        is u32; ``iet`` and ``iet_steps`` are null at ``k = 0``); a sampled run's ``t``
        and ``iet`` are computed from ``step`` (the same bits as the run's grid times);
        ``s`` is the Euclidean norm of the trigger signal (``|e_i|`` or
        ``|sigma_i|``) and ``g`` the trigger function at the event; ``u`` the new
        control. Schema: README, Data; windowed rates:
        :func:`etsmc.analysis.event_rate`."""
        from etsmc import _frames

        return _frames.events_frame(self.raw)

    def summary(self) -> pl.DataFrame:
        """One row per follower: events, events per step, inter-event times, settling
        time (to ``scenario.settle_tol``), final/RMS/tail-RMS tracking error and
        control effort ``integral |u| dt``. ``iet_median`` needs the event log: it is
        null when ``record = "summary"`` (min and max are kept either way). A run that
        stopped at a Zeno follower (:attr:`zeno`) adds ``t_zeno``, null but on its row."""
        from etsmc import _frames

        return _frames.summary_frame(self.raw)


def simulate(
    scenario: Scenario,
    *,
    record_every: int | None = None,
    record: str | None = None,
    threads: int | None = None,
    memory_budget: int | Literal["auto"] | None = "auto",
) -> Result:
    """Runs a scenario (README, Semantics: RK4 on the grid ``t_k = k dt``, held controls).

    Parameters
    ----------
    scenario : Scenario
        Anything else is a ``TypeError`` (the one argument whose wrong kind is not a
        :class:`ConfigError`).
    record_every : int, optional
        Overrides ``scenario.record_every``.
    record : {"full", "events", "summary"}, optional
        Overrides ``scenario.record``.
    threads : int, optional
        Worker threads for the run, from 1 to 1024 (``etsmc_core::sim::MAX_THREADS``;
        None: the compiled module's default, all cores). Anything else (0, a bool, a
        float, a string) is a :class:`ConfigError` with field ``threads``. The result
        is bit-identical for every thread count (see the determinism policy in
        :mod:`etsmc`).
    memory_budget : int, "auto" or None
        The most memory, in bytes, the run may take. Its output size is estimated
        before any work (the trajectory exactly, the event log as if every follower
        fired at every step); a run above the budget is refused with a
        :class:`ConfigError` (field ``memory_budget``) giving the estimate and the
        options that shrink it (``record_every``, ``record="events"`` or
        ``"summary"``). ``"auto"`` (the default): half of the memory available now
        (``MemAvailable`` of ``/proc/meminfo``; no limit where that cannot be read).
        None: no limit. An integer budget is at most ``2**63``.

    Returns
    -------
    Result

    Raises
    ------
    TypeError
        ``scenario`` is not a :class:`~etsmc.Scenario`.
    ConfigError
        An argument is of the wrong kind or out of range (``.field`` names it:
        ``record_every``, ``record``, ``threads``, ``memory_budget``), the scenario
        is invalid (GraphError: a follower is unreachable; ExpressionError: an
        expression does not compile), or its estimated memory is above
        ``memory_budget``; always before any work.
    SimulationError
        A state became non-finite (``err.agent``, ``err.t``, ``err.value``);
        ``Result(err.partial, scenario)`` gives the frames of the run up to then.
    KeyboardInterrupt
        Ctrl-C (SIGINT) during the run, within 0.2 s.

    Examples
    --------
    >>> from etsmc import presets, simulate
    >>> result = simulate(presets.sinha2017(dt=1e-3, t_end=1.0), record="events")
    >>> result.steps, result.trajectory is None
    (1000, True)
    >>> result.summary().columns[:3]
    ['agent', 'events', 'events_per_step']
    """
    from etsmc import _etsmc

    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate() takes a Scenario, got {type(scenario).__name__}")
    changes = {k: v for k, v in (("record_every", record_every), ("record", record)) if v is not None}
    if changes:
        scenario = scenario.with_overrides(changes)
    budget = _memory.resolve_budget(memory_budget)
    return Result(_etsmc.simulate(scenario._spec, threads=threads, memory_budget=budget), scenario)
