"""Scenarios: the typed keyword API over the scenario format (docs/scenario.md).

The classes here hold a scenario and document it; they do not check it. Every key,
default, type and range is read and checked once, in Rust, when a :class:`Scenario` is
made (from keywords, a dict or a file); an error is a :class:`~etsmc.ConfigError`
whose ``.field`` (``followers[2].x0``) and ``.path`` (``("followers", 2, "x0")``) name
the value.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from collections.abc import Mapping
from typing import Any

from etsmc import _etsmc, _toml
from etsmc.errors import config_error
from etsmc.graph import Graph, GraphReport
from etsmc.table import FollowerKind, FollowerTable

__all__ = ["Controller", "Follower", "Leader", "Scenario", "Trigger"]


def _real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and type(value).__name__ != "bool_"


def _float(value: Any) -> Any:
    """``float(value)`` for a real number that has one; anything else as it is (the
    scenario's reader names it when it is refused)."""
    if _real(value):
        try:
            return float(value)
        except (OverflowError, ValueError):
            return value
    return value


def _floats(value: Any, m: int = 1) -> Any:
    """A number (``m`` copies) or a list of numbers as a tuple of floats; anything else
    as it is."""
    if _real(value):
        return (_float(value),) * m
    if isinstance(value, (list, tuple)) or (hasattr(value, "tolist") and not isinstance(value, str)):
        items = value.tolist() if hasattr(value, "tolist") else value
        if isinstance(items, list | tuple):
            return tuple(_float(v) for v in items)
    return value


def _strings(value: Any, m: int = 1) -> Any:
    """One string (``m`` copies) or a list of them as a tuple; anything else as it is."""
    if isinstance(value, str):
        return (value,) * m
    if isinstance(value, (list, tuple)):
        return tuple(value)
    return value


def _one_or_list(values: Any) -> Any:
    if isinstance(values, tuple):
        return values[0] if len(values) == 1 else list(values)
    return values


@dataclasses.dataclass(frozen=True, kw_only=True)
class Trigger:
    """An event trigger (README, Semantics): a rule, its parameters and the options.

    Which parameters a rule takes, and their ranges, are checked when the scenario is
    made; the class methods get them right by construction. The trigger table of a
    scenario file (docs/scenario.md) holds the rule, its parameters and the options side
    by side.

    Parameters
    ----------
    rule : str
        ``sinha2017 | periodic | static | relative | decaying | dynamic``.
    params : mapping of str to float
        The rule's parameters, e.g. ``{"h": 1e-3}`` for ``periodic``.
    signal : str
        ``tracking`` (the tracking error ``e_i``) or ``sigma`` (the local sliding
        variable).
    mode : str or None
        ``level`` or ``gap`` (since the last event); None for the rule's default.
    min_interval : float
        Dwell time: no event sooner than this after the last one.
    max_interval : float
        Heartbeat: an event at the latest this long after the last one.

    Examples
    --------
    >>> Trigger.periodic(1e-3)
    Trigger(rule='periodic', params={'h': 0.001}, signal='tracking', mode=None, min_interval=0.0, max_interval=inf)
    >>> Trigger.static(0.01, signal="sigma").params
    {'c0': 0.01}
    """

    rule: str
    params: Mapping[str, float] = dataclasses.field(default_factory=dict)
    signal: str = "tracking"
    mode: str | None = None
    min_interval: float = 0.0
    max_interval: float = math.inf

    def __post_init__(self) -> None:
        if isinstance(self.params, Mapping):
            object.__setattr__(self, "params", {k: _float(v) for k, v in self.params.items()})

    def __hash__(self) -> int:
        params = tuple(sorted(self.params.items())) if isinstance(self.params, Mapping) else self.params
        return hash((self.rule, params, self.signal, self.mode, self.min_interval, self.max_interval))
        object.__setattr__(self, "min_interval", _float(self.min_interval))
        object.__setattr__(self, "max_interval", _float(self.max_interval))

    # -- one constructor per rule -------------------------------------------------

    @classmethod
    def sinha2017(cls, *, g1: float, g2: float, c0: float, c1: float, beta: float, **options: Any) -> Trigger:
        """Eq. (27): fire when ``|g1 s + g2 s'^2| >= c0 + c1 exp(-beta t)``."""
        return cls(rule="sinha2017", params=dict(g1=g1, g2=g2, c0=c0, c1=c1, beta=beta), **options)

    @classmethod
    def periodic(cls, h: float, **options: Any) -> Trigger:
        """Sample every ``h`` (``h = dt``: continuous control)."""
        return cls(rule="periodic", params={"h": h}, **options)

    @classmethod
    def static(cls, c0: float, **options: Any) -> Trigger:
        """Fire when ``|s| >= c0``."""
        return cls(rule="static", params={"c0": c0}, **options)

    @classmethod
    def relative(cls, delta: float, c0: float, **options: Any) -> Trigger:
        """Fire when the gap ``|eps| >= delta |s| + c0`` (Tabuada 2007)."""
        return cls(rule="relative", params={"delta": delta, "c0": c0}, **options)

    @classmethod
    def decaying(cls, c0: float, c1: float, beta: float, **options: Any) -> Trigger:
        """Fire when the gap ``|eps| >= c0 + c1 exp(-beta t)`` (Seyboth 2013)."""
        return cls(rule="decaying", params={"c0": c0, "c1": c1, "beta": beta}, **options)

    @classmethod
    def dynamic(cls, delta: float, lambda_: float, theta: float, eta0: float = 0.0, **options: Any) -> Trigger:
        """Girard's (2013) dynamic trigger with internal state ``eta``."""
        return cls(
            rule="dynamic", params={"delta": delta, "lambda": lambda_, "theta": theta, "eta0": eta0}, **options
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``[trigger]`` table: ``rule``, the parameters, then the options."""
        params = dict(self.params) if isinstance(self.params, Mapping) else {"params": self.params}
        out: dict[str, Any] = {"rule": self.rule, **params, "signal": self.signal}
        if self.mode is not None:
            out["mode"] = self.mode
        out["min_interval"] = self.min_interval
        out["max_interval"] = self.max_interval
        return out

    @classmethod
    def _canonical(cls, d: Mapping[str, Any] | None) -> Trigger | None:
        return None if d is None else cls(**d)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Controller:
    """The control law (README, Semantics) and its reaching law ``r(s) = K |s|^tau sign(s)``.

    Parameters
    ----------
    law : str
        ``paper`` (eq. 13 as printed), ``cancel`` (exact model cancellation) or
        ``local`` (distributed).
    K : float
        Gain, ``> 0``.
    tau : float
        Exponent in ``(0, 1)``.

    Examples
    --------
    >>> Controller(law="cancel", K=15, tau=0.5)
    Controller(law='cancel', K=15.0, tau=0.5)
    """

    law: str
    K: float
    tau: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _float(self.K))
        object.__setattr__(self, "tau", _float(self.tau))

    def to_dict(self) -> dict[str, Any]:
        """The ``[controller]`` table."""
        return {"law": self.law, "K": self.K, "tau": self.tau}


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Agent:
    """The fields the leader and the followers share."""

    dynamics: tuple[str, ...]
    x0: tuple[float, ...]
    disturbance: tuple[str, ...] = "0"  # type: ignore[assignment]  # normalized to m entries

    def __post_init__(self) -> None:
        x0 = _floats(self.x0)
        object.__setattr__(self, "x0", x0)
        m = len(x0) if isinstance(x0, tuple) else 1
        object.__setattr__(self, "dynamics", _strings(self.dynamics))
        object.__setattr__(self, "disturbance", _strings(self.disturbance, m))

    @property
    def m(self) -> int:
        """State dimension."""
        return len(self.x0) if isinstance(self.x0, tuple) else 1

    def to_dict(self) -> dict[str, Any]:
        """The agent's table (``[leader]`` or one ``[[followers]]``)."""
        return {
            "dynamics": _one_or_list(self.dynamics),
            "x0": _one_or_list(self.x0),
            "disturbance": _one_or_list(self.disturbance),
        }


@dataclasses.dataclass(frozen=True, kw_only=True)
class Leader(_Agent):
    """The leader (agent 0): ``dx0/dt = v0(t, x0) + d0(t)``.

    ``x0`` fixes the state dimension m: a number means m = 1, a list of m numbers
    m > 1. ``dynamics`` is then one expression (m = 1) or a list of m, in ``t`` and
    ``x`` (``x[j]`` for m > 1); the disturbance may be one expression for every
    component. The fields are stored as tuples of m entries.

    Examples
    --------
    >>> Leader(dynamics="sin(t)", x0=0).m
    1
    >>> Leader(dynamics=["x[1]", "-x[0]"], x0=[1, 0]).disturbance
    ('0', '0')
    """


@dataclasses.dataclass(frozen=True, kw_only=True)
class Follower(_Agent):
    """Follower i: ``dxi/dt = fi(t, xi) + ui + di(t)``, with formation offset ``alpha_i``.

    ``x0``, ``dynamics`` and ``disturbance`` as for :class:`Leader`; ``offset`` is a
    number (every component) or a list of m. ``trigger``, if given, replaces the
    scenario's trigger for this follower.

    Examples
    --------
    >>> f = Follower(dynamics="0.1*sin(x)", x0=10, offset=2)
    >>> f.offset, f.trigger
    ((2.0,), None)
    """

    offset: tuple[float, ...] = 0.0  # type: ignore[assignment]  # normalized to m entries
    trigger: Trigger | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "offset", _floats(self.offset, self.m))

    def to_dict(self) -> dict[str, Any]:
        """One ``[[followers]]`` table (with its ``trigger`` table, if any)."""
        out = super().to_dict()
        out["offset"] = _one_or_list(self.offset)
        if self.trigger is not None:
            out["trigger"] = _table_of(self.trigger)
        return out


def _table_of(value: Any) -> Any:
    """A part of a scenario as its table (a Trigger, a Graph, a list of followers ...),
    anything else as it is: how overrides and constructors hand values to the reader."""
    if isinstance(value, FollowerTable):
        return value._table()
    if hasattr(value, "to_dict") and not isinstance(value, Mapping):
        return value.to_dict()
    if isinstance(value, (list, tuple)) and value and all(hasattr(v, "to_dict") for v in value):
        return [v.to_dict() for v in value]
    return value


_FIELDS = {
    "t_end": "simulation",
    "dt": "simulation",
    "record_every": "simulation",
    "record": "simulation",
    "settle_tol": "simulation",
}


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scenario:
    """A complete run: agents, graph, control law, trigger and simulation settings.

    Build it with keywords, from a dict of the file's structure (:meth:`from_dict`) or
    from a scenario file (:meth:`from_toml`); :func:`etsmc.presets.sinha2017` gives
    the paper's example. The format, every key with its default and meaning, is in
    docs/scenario.md. Everything is checked when the scenario is made, once, in Rust:
    a bad value is a :class:`~etsmc.ConfigError` naming it (``.field``, ``.path``),
    except followers the leader does not reach, which :meth:`check` reports and
    :func:`~etsmc.simulate` refuses (:class:`~etsmc.GraphError`).

    Parameters
    ----------
    leader : Leader
    followers : sequence of Follower, or FollowerTable
        Followers 1..N in index order; a :class:`~etsmc.FollowerTable` (a few kinds
        and numpy columns) for large swarms, kept as it is. A list whose followers
        share a few dynamics runs as fast as the equal table (they are grouped into
        kinds).
    graph : Graph
    controller : Controller
    trigger : Trigger
        The trigger of every follower without its own.
    t_end, dt : float
        Final time and step; the grid is ``t_k = k dt``, ``k = 0..round(t_end/dt)``.
    record_every : int
        Record the trajectory every this many steps (and at t = 0).
    record : str
        ``full`` (trajectory and events), ``events`` (events, no trajectory) or
        ``summary`` (neither; O(N) memory).
    settle_tol : float
        Tolerance of the settling time in the summary (our extension; 1e-2).
    definitions : mapping of str to str
        Named sub-expressions usable in every expression, in order.

    Examples
    --------
    >>> s = Scenario(
    ...     leader=Leader(dynamics="cos(t)", x0=0),
    ...     followers=[Follower(dynamics="0", x0=1), Follower(dynamics="-x", x0=-1)],
    ...     graph=Graph.from_edges([(2, 1, 1.0)], pinning=[1, 0]),
    ...     controller=Controller(law="cancel", K=5, tau=0.5),
    ...     trigger=Trigger.periodic(1e-3),
    ...     t_end=1.0, dt=1e-3,
    ... )
    >>> s.m, s.n, s.steps
    (1, 2, 1000)
    >>> Scenario.from_dict(s.to_dict()) == s
    True
    """

    leader: Leader
    followers: tuple[Follower, ...] | FollowerTable
    graph: Graph
    controller: Controller
    trigger: Trigger
    t_end: float
    dt: float
    record_every: int = 1
    record: str = "full"
    settle_tol: float = 1e-2
    definitions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    _spec: Any = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.followers, FollowerTable) and isinstance(self.followers, (list, tuple)):
            object.__setattr__(self, "followers", tuple(self.followers))
        object.__setattr__(self, "t_end", _float(self.t_end))
        object.__setattr__(self, "dt", _float(self.dt))
        object.__setattr__(self, "settle_tol", _float(self.settle_tol))
        if isinstance(self.definitions, Mapping):
            object.__setattr__(self, "definitions", dict(self.definitions))
        object.__setattr__(self, "_spec", _etsmc.Spec(self.to_dict()))

    @classmethod
    def _from_spec(cls, spec: Any, keep: Scenario | None = None) -> Scenario:
        """The typed scenario of a validated spec (no second check); ``keep``'s
        followers and graph are reused when the spec has the same ones."""
        c = spec.canonical()
        out = cls.__new__(cls)
        sim = c["simulation"]
        fields: dict[str, Any] = {
            "leader": Leader(**c["leader"]),
            "controller": Controller(**c["controller"]),
            "trigger": Trigger(**c["trigger"]),
            "definitions": c["definitions"],
            **sim,
        }
        if keep is not None:
            fields["followers"], fields["graph"] = keep.followers, keep.graph
        else:
            fields["followers"] = _followers(c["followers"])
            fields["graph"] = Graph._canonical(c["graph"])
        for name, value in fields.items():
            object.__setattr__(out, name, value)
        object.__setattr__(out, "_spec", spec)
        return out

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled by its fields (the compiled spec is made again when unpickled).
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        return (_rebuild, (fields,))

    @property
    def m(self) -> int:
        """State dimension."""
        return int(self._spec.m)

    @property
    def n(self) -> int:
        """Number of followers N."""
        return int(self._spec.n)

    @property
    def steps(self) -> int:
        """Number of steps, ``round(t_end / dt)``."""
        return int(self._spec.steps)

    # -- dict and TOML ------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """From the structure of a scenario file (docs/scenario.md) as a dict.

        Unknown keys, missing keys, wrong types and values out of range raise
        :class:`~etsmc.ConfigError` naming the key. A follower's ``trigger`` table with
        a ``rule`` replaces the scenario's trigger; without one, its keys override the
        scenario's.

        Examples
        --------
        >>> s = Scenario.from_dict({
        ...     "simulation": {"t_end": 1.0, "dt": 1e-3},
        ...     "graph": {"pinning": [1]},
        ...     "leader": {"dynamics": "0", "x0": 0.0},
        ...     "followers": [{"dynamics": "0", "x0": 1.0, "trigger": {"h": 2e-3}}],
        ...     "controller": {"law": "cancel", "K": 5.0, "tau": 0.5},
        ...     "trigger": {"rule": "periodic", "h": 1e-3},
        ... })
        >>> s.followers[0].trigger.params
        {'h': 0.002}
        >>> from etsmc import ConfigError, presets
        >>> d = presets.sinha2017().to_dict()
        >>> d["simulation"]["dtt"] = 1e-3
        >>> try:
        ...     Scenario.from_dict(d)
        ... except ConfigError as err:
        ...     print(err.path, err)
        ('simulation', 'dtt') simulation.dtt: unknown key 'dtt' in [simulation]; expected one of ['t_end', 'dt', 'record_every', 'record', 'settle_tol']
        """
        return cls._from_spec(_etsmc.Spec(data))

    def to_dict(self) -> dict[str, Any]:
        """The structure of a scenario file, every default written out.

        Per-follower triggers are written in full (with their ``rule``), so
        ``Scenario.from_dict(s.to_dict()) == s``; a :class:`~etsmc.FollowerTable` and
        :class:`~etsmc.EdgeColumns` are written as their columns (numpy arrays).
        """
        return {
            "simulation": {k: getattr(self, k) for k in _FIELDS},
            "definitions": _table_of(self.definitions),
            "graph": _table_of(self.graph),
            "leader": _table_of(self.leader),
            "followers": _table_of(self.followers) if self.followers else [],
            "controller": _table_of(self.controller),
            "trigger": _table_of(self.trigger),
        }

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Scenario:
        """Reads a scenario file; a file that is not UTF-8 TOML is a
        :class:`~etsmc.ConfigError` naming the file.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from etsmc import presets
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "paper.toml"
        >>> s = presets.sinha2017()
        >>> _ = s.to_toml(p)
        >>> Scenario.from_toml(p) == s
        True
        """
        return cls.from_dict(_toml.load(path))

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The scenario file's text; written to ``path`` too when given."""
        text = _toml.dumps(self.to_dict(), header="etsmc scenario (docs/scenario.md)")
        if path is not None:
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
        return text

    # -- derived scenarios --------------------------------------------------------

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **kw: Any) -> Scenario:
        """A copy with some settings changed, e.g. for parameter sweeps.

        Keys are paths into the scenario's table (docs/scenario.md): ``controller.K``,
        ``trigger.c0``, ``followers[2].x0`` (followers numbered 1..N), a whole table
        (``trigger``, ``controller``, ``graph``, ``followers``: a table or an object
        such as a :class:`Trigger` replaces it, so ``trigger = {"rule": "periodic", "h":
        1e-2}`` changes the rule), or the names of the simulation settings (``dt``,
        ``t_end``, ``record_every``, ``record``, ``settle_tol``). As keywords, write
        ``__`` for the dot (``controller__K=10``). The overrides are applied to the
        validated scenario in Rust and checked there; a misspelled key is an error
        listing the valid ones. Followers with their own trigger keep it when
        ``trigger.*`` changes.

        Examples
        --------
        >>> from etsmc import presets
        >>> s = presets.sinha2017().with_overrides(dt=1e-3, controller__K=10.0)
        >>> s.dt, s.controller.K
        (0.001, 10.0)
        >>> presets.sinha2017().with_overrides({"followers[1].x0": 5.0}).followers[0].x0
        (5.0,)
        >>> presets.sinha2017().with_overrides(trigger={"rule": "periodic", "h": 1e-2}).trigger.rule
        'periodic'
        """
        items = _override_items(overrides, kw)
        if not items:
            return self
        spec = self._spec.with_overrides(items)
        touched = any(k.split(".")[0].split("[")[0] in ("followers", "graph") for k, _ in items)
        return Scenario._from_spec(spec, keep=None if touched else self)

    # -- checks -------------------------------------------------------------------

    def check(self) -> GraphReport:
        """The graph checks (README, Semantics): reachability, ``eig(L)``,
        ``lambda_2`` and warnings such as ``beta`` outside ``(0, lambda_2)``.

        Followers the leader does not reach are reported, not raised.

        Examples
        --------
        >>> from etsmc import presets
        >>> report = presets.sinha2017().check()
        >>> round(report.lambda2, 6)
        1.0
        >>> any("beta" in w for w in report.warnings)
        True
        """
        return GraphReport._from_raw(_etsmc.check(self._spec))


def _override_items(overrides: Mapping[str, Any] | None, kw: Mapping[str, Any]) -> list[tuple[Any, Any]]:
    """``(path, value)`` pairs for the compiled module: keyword names with ``__`` for
    the dot, objects as their tables."""
    if overrides is not None and not isinstance(overrides, Mapping):
        raise config_error("overrides", f"overrides: expected a dict of key: value, got {type(overrides).__name__}")
    items = {**(overrides or {}), **{k.replace("__", "."): v for k, v in kw.items()}}
    return [(k, _table_of(v)) for k, v in items.items()]


def _followers(c: Any) -> tuple[Follower, ...] | FollowerTable:
    if isinstance(c, Mapping):
        kinds = [FollowerKind(trigger=Trigger._canonical(k.pop("trigger")), **k) for k in c["kinds"]]
        return FollowerTable._trusted(kinds, c["kind"], c["x0"], c["offset"])
    out = []
    for f in c:
        f = dict(f)
        f["trigger"] = Trigger._canonical(f["trigger"])
        out.append(Follower(**f))
    return tuple(out)


def _rebuild(fields: dict[str, Any]) -> Scenario:
    """Unpickling: a scenario from its fields."""
    return Scenario(**fields)
