"""Scenarios: the typed keyword API, and the dict/TOML schema of SPEC section 8."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from collections.abc import Mapping
from typing import Any

from etsmc import _schema, _toml
from etsmc.errors import config_error
from etsmc.graph import EdgeColumns, Graph, GraphReport
from etsmc.table import FollowerTable

__all__ = ["Controller", "Follower", "Leader", "Scenario", "Trigger"]

_TRIGGER_OPTIONS = ("signal", "mode", "min_interval", "max_interval")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Trigger:
    """An event trigger (SPEC section 4): a rule, its parameters and the options.

    Which parameters a rule takes (and their ranges) is checked in Rust; use the
    class methods to get them right by construction.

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
        _schema.string(self.rule, "rule")
        params = _schema.table(self.params, "params", "the trigger's parameters")
        clean = {}
        for name, value in params.items():
            if name in ("rule", *_TRIGGER_OPTIONS):
                raise _schema.fail(name, f"{name!r} is an option of the trigger, not a rule parameter")
            clean[name] = _schema.number(value, name)
        object.__setattr__(self, "params", clean)
        _schema.string(self.signal, "signal")
        _schema.optional_string(self.mode, "mode")
        object.__setattr__(self, "min_interval", _schema.number(self.min_interval, "min_interval"))
        object.__setattr__(self, "max_interval", _schema.number(self.max_interval, "max_interval"))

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

    # -- schema -------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The ``[trigger]`` table: ``rule``, the parameters, then the options."""
        out: dict[str, Any] = {"rule": self.rule, **self.params, "signal": self.signal}
        if self.mode is not None:
            out["mode"] = self.mode
        out["min_interval"] = self.min_interval
        out["max_interval"] = self.max_interval
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, base: Trigger | None = None) -> Trigger:
        """From a ``[trigger]`` table; without ``rule``, ``data`` overrides ``base``."""
        if "rule" in data or base is None:
            if "rule" not in data:
                raise _schema.fail("rule", "missing key 'rule' in [trigger]")
            fields: dict[str, Any] = {"rule": data["rule"], "params": {}}
        else:
            fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(cls)}
            fields["params"] = dict(base.params)
        for key, value in data.items():
            if key in _TRIGGER_OPTIONS:
                fields[key] = value
            elif key != "rule":
                fields["params"][key] = value
        return cls(**fields)

    def _desc(self) -> dict[str, Any]:
        return {
            "rule": self.rule,
            "params": dict(self.params),
            "signal": self.signal,
            "mode": self.mode,
            "min_interval": self.min_interval,
            "max_interval": self.max_interval,
        }


@dataclasses.dataclass(frozen=True, kw_only=True)
class Controller:
    """The control law (SPEC section 3) and its reaching law ``r(s) = K |s|^tau sign(s)``.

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
        _schema.string(self.law, "law")
        object.__setattr__(self, "K", _schema.number(self.K, "K"))
        object.__setattr__(self, "tau", _schema.number(self.tau, "tau"))

    def to_dict(self) -> dict[str, Any]:
        """The ``[controller]`` table."""
        return {"law": self.law, "K": self.K, "tau": self.tau}


def _scalar_or_list(values: tuple[Any, ...]) -> Any:
    return values[0] if len(values) == 1 else list(values)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Agent:
    """The fields the leader and the followers share."""

    dynamics: tuple[str, ...]
    x0: tuple[float, ...]
    disturbance: tuple[str, ...] = "0"  # type: ignore[assignment]  # normalized to m entries

    def __post_init__(self) -> None:
        x0 = _schema.vector(self.x0, "x0", None)
        object.__setattr__(self, "x0", x0)
        m = len(x0)
        object.__setattr__(self, "dynamics", _schema.expressions(self.dynamics, "dynamics", m, broadcast=False))
        object.__setattr__(
            self, "disturbance", _schema.expressions(self.disturbance, "disturbance", m, broadcast=True)
        )

    @property
    def m(self) -> int:
        """State dimension."""
        return len(self.x0)

    def to_dict(self) -> dict[str, Any]:
        """The agent's table (``[leader]`` or one ``[[followers]]``)."""
        return {
            "dynamics": _scalar_or_list(self.dynamics),
            "x0": _scalar_or_list(self.x0),
            "disturbance": _scalar_or_list(self.disturbance),
        }

    def _desc(self) -> dict[str, Any]:
        return {"dynamics": list(self.dynamics), "x0": list(self.x0), "disturbance": list(self.disturbance)}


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
        object.__setattr__(self, "offset", _schema.vector(self.offset, "offset", self.m))
        if self.trigger is not None and not isinstance(self.trigger, Trigger):
            raise _schema.fail("trigger", f"expected a Trigger or None, got {_schema.describe(self.trigger)}")

    def to_dict(self) -> dict[str, Any]:
        """One ``[[followers]]`` table (with its ``trigger`` table, if any)."""
        out = super().to_dict()
        out["offset"] = _scalar_or_list(self.offset)
        if self.trigger is not None:
            out["trigger"] = self.trigger.to_dict()
        return out

    def _desc(self) -> dict[str, Any]:
        out = super()._desc()
        out["offset"] = list(self.offset)
        out["trigger"] = None if self.trigger is None else self.trigger._desc()
        return out


_SIMULATION_KEYS = ("t_end", "dt", "record_every", "record", "settle_tol")
_SECTIONS = ("simulation", "definitions", "graph", "leader", "followers", "controller", "trigger")
_FOLLOWER_PATH = re.compile(r"followers\[(\d+)\]")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scenario:
    """A complete run: agents, graph, control law, trigger and simulation settings.

    Build it with keywords, from a dict of the TOML structure (:meth:`from_dict`) or
    from a scenario file (:meth:`from_toml`); :func:`etsmc.presets.sinha2017` gives
    the paper's example. The shape is checked on construction, everything else
    (ranges, names, expressions, graph) when it is simulated or :meth:`check`-ed.

    Parameters
    ----------
    leader : Leader
    followers : sequence of Follower, or FollowerTable
        Followers 1..N in index order; a :class:`~etsmc.FollowerTable` (a few kinds
        and numpy columns) for large swarms, kept as it is.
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
    >>> s.m, s.n
    (1, 2)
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

    def __post_init__(self) -> None:
        for name, cls in (("leader", Leader), ("graph", Graph), ("controller", Controller), ("trigger", Trigger)):
            if not isinstance(getattr(self, name), cls):
                raise _schema.fail(name, f"expected a {cls.__name__}, got {_schema.describe(getattr(self, name))}")
        if isinstance(self.followers, FollowerTable):
            if self.followers.m != self.leader.m:
                raise _schema.fail(
                    "followers.x0",
                    f"has {self.followers.m} components but the leader's x0 has {self.leader.m} (m = {self.leader.m})",
                )
        else:
            followers = _schema.sequence(self.followers, "followers", "a list of Follower or a FollowerTable")
            for k, f in enumerate(followers, start=1):
                if not isinstance(f, Follower):
                    raise _schema.fail(f"followers[{k}]", f"expected a Follower, got {_schema.describe(f)}")
                if f.m != self.leader.m:
                    raise _schema.fail(
                        f"followers[{k}].x0",
                        f"has {f.m} components but the leader's x0 has {self.leader.m} (m = {self.leader.m})",
                    )
            object.__setattr__(self, "followers", tuple(followers))
        object.__setattr__(self, "t_end", _schema.number(self.t_end, "simulation.t_end"))
        object.__setattr__(self, "dt", _schema.number(self.dt, "simulation.dt"))
        object.__setattr__(self, "record_every", _schema.integer(self.record_every, "simulation.record_every"))
        _schema.string(self.record, "simulation.record")
        object.__setattr__(self, "settle_tol", _schema.number(self.settle_tol, "simulation.settle_tol"))
        defs = _schema.table(self.definitions, "definitions", "[definitions]")
        object.__setattr__(
            self, "definitions", {k: _schema.string(v, f"definitions.{k}") for k, v in defs.items()}
        )

    @property
    def m(self) -> int:
        """State dimension."""
        return self.leader.m

    @property
    def n(self) -> int:
        """Number of followers N."""
        return len(self.followers)

    @property
    def steps(self) -> int:
        """Number of steps, ``round(t_end / dt)``."""
        return round(self.t_end / self.dt)

    # -- dict and TOML ------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """From the structure of a scenario file (SPEC section 8) as a dict.

        Unknown keys, missing keys and wrong types raise :class:`~etsmc.ConfigError`
        naming the key. A follower's ``trigger`` table with a ``rule`` replaces the
        scenario's trigger; without one, its keys override the scenario's.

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
        ...     print(err)
        simulation.dtt: unknown key 'dtt' in [simulation]; expected one of ['dt', 'record', 'record_every', 'settle_tol', 't_end']
        """
        if not isinstance(data, Mapping):
            raise config_error(None, f"a scenario must be a table (a dict), got {_schema.describe(data)}")
        data = _schema.table(data, "", "a scenario")
        _schema.keys(data, "the scenario", "", optional=_SECTIONS)

        def section(name: str) -> Any:
            if name not in data:
                raise _schema.fail(name, f"missing key {name!r} in the scenario: the table [{name}] is required")
            return data[name]

        sim = _schema.table(section("simulation"), "simulation", "[simulation]")
        _schema.keys(sim, "[simulation]", "simulation", required=("t_end", "dt"), optional=_SIMULATION_KEYS[2:])
        defs = _schema.table(data.get("definitions", {}), "definitions", "[definitions]")
        graph_data = section("graph")
        with _schema.within("graph"):
            graph = Graph.from_dict(_schema.table(graph_data, "", "[graph]"))
        leader_data = _schema.table(section("leader"), "leader", "[leader]")
        _schema.keys(leader_data, "[leader]", "leader", required=("dynamics", "x0"), optional=("disturbance",))
        with _schema.within("leader"):
            leader = Leader(**leader_data)
        ctrl = _schema.table(section("controller"), "controller", "[controller]")
        _schema.keys(ctrl, "[controller]", "controller", required=("law", "K", "tau"))
        with _schema.within("controller"):
            controller = Controller(**ctrl)
        trigger_data = section("trigger")
        with _schema.within("trigger"):
            trigger = Trigger.from_dict(_schema.table(trigger_data, "", "[trigger]"))
        entries = _schema.sequence(section("followers"), "followers", "an array of [[followers]] tables")
        followers = []
        for k, entry in enumerate(entries, start=1):
            path = f"followers[{k}]"
            label = f"[[followers]] (follower {k})"
            entry = dict(_schema.table(entry, path, label))
            _schema.keys(entry, label, path, required=("dynamics", "x0"),
                         optional=("offset", "disturbance", "trigger"))  # fmt: skip
            if "trigger" in entry:
                with _schema.within(f"{path}.trigger"):
                    own = _schema.table(entry["trigger"], "", f"[followers.trigger] (follower {k})")
                    entry["trigger"] = Trigger.from_dict(own, base=trigger)
            with _schema.within(path):
                followers.append(Follower(**entry))
        return cls(
            leader=leader,
            followers=tuple(followers),
            graph=graph,
            controller=controller,
            trigger=trigger,
            definitions=defs,
            **{k: sim[k] for k in _SIMULATION_KEYS if k in sim},
        )

    def to_dict(self) -> dict[str, Any]:
        """The structure of a scenario file, every default written out.

        Per-follower triggers are written in full (with their ``rule``), so
        ``Scenario.from_dict(s.to_dict()) == s``.
        """
        return {
            "simulation": {k: getattr(self, k) for k in _SIMULATION_KEYS},
            "definitions": dict(self.definitions),
            "graph": self.graph.to_dict(),
            "leader": self.leader.to_dict(),
            "followers": [f.to_dict() for f in self.followers],
            "controller": self.controller.to_dict(),
            "trigger": self.trigger.to_dict(),
        }

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Scenario:
        """Reads a scenario file; a TOML syntax error is a :class:`~etsmc.ConfigError`.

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
        with open(path, "rb") as fh:
            try:
                data = tomllib.load(fh)
            except tomllib.TOMLDecodeError as err:
                raise config_error(None, f"{os.fspath(path)}: invalid TOML: {err}") from None
        return cls.from_dict(data)

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The scenario file's text; written to ``path`` too when given."""
        text = _toml.dumps(self.to_dict(), header="etsmc scenario (SPEC section 8)")
        if path is not None:
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
        return text

    # -- derived scenarios --------------------------------------------------------

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **kw: Any) -> Scenario:
        """A copy with some settings changed, e.g. for parameter sweeps.

        Keys are field names of :class:`Scenario` (``dt``, ``trigger``, ``followers``,
        ...), taking the same values as the constructor, or dotted paths into the
        scenario's dict (:meth:`to_dict`), such as ``controller.K``, ``trigger.c0`` or
        ``followers[2].x0`` (followers numbered 1..N); as keywords, write ``__`` for
        the dot (``controller__K=10``). Dotted overrides are re-validated like a
        scenario file. Followers with their own trigger keep it when ``trigger.*``
        changes.

        Examples
        --------
        >>> from etsmc import presets
        >>> s = presets.sinha2017().with_overrides(dt=1e-3, controller__K=10.0)
        >>> s.dt, s.controller.K
        (0.001, 10.0)
        >>> presets.sinha2017().with_overrides({"followers[1].x0": 5.0}).followers[0].x0
        (5.0,)
        """
        items = {**(overrides or {}), **{k.replace("__", "."): v for k, v in kw.items()}}
        names = {f.name for f in dataclasses.fields(self)}
        direct = {k: v for k, v in items.items() if k in names}
        dotted = {k: v for k, v in items.items() if k not in names}
        out = dataclasses.replace(self, **direct) if direct else self
        if not dotted:
            return out
        columnar = isinstance(out.followers, FollowerTable) or isinstance(out.graph.edges, EdgeColumns)
        if columnar and not any(re.match(r"(followers|graph)\b", p) for p in dotted):
            # A large swarm: re-validate all but its followers and graph, which stay as
            # they are (columns, not a dict per follower).
            light = dataclasses.replace(out, followers=(out.followers[0],), graph=Graph(pinning=(1.0,)))
            data = light.to_dict()
            for path, value in dotted.items():
                _set_path(data, path, value)
            return dataclasses.replace(Scenario.from_dict(data), followers=out.followers, graph=out.graph)
        data = out.to_dict()
        for path, value in dotted.items():
            _set_path(data, path, value)
        return Scenario.from_dict(data)

    # -- checks -------------------------------------------------------------------

    def check(self) -> GraphReport:
        """The graph checks of SPEC section 2, and the whole scenario validated.

        Raises :class:`~etsmc.ConfigError` (or one of its subclasses) for anything
        that would stop a run.

        Examples
        --------
        >>> from etsmc import presets
        >>> report = presets.sinha2017().check()
        >>> round(report.lambda2, 6)
        1.0
        >>> any("beta" in w for w in report.warnings)
        True
        """
        from etsmc import _etsmc

        return GraphReport._from_raw(_etsmc.check(self._desc()))

    def _desc(self) -> dict[str, Any]:
        """The normalized description the compiled module takes."""
        return {
            "m": self.m,
            "t_end": self.t_end,
            "dt": self.dt,
            "record_every": self.record_every,
            "record": self.record,
            "settle_tol": self.settle_tol,
            "definitions": [[k, v] for k, v in self.definitions.items()],
            "leader": self.leader._desc(),
            "followers": (
                self.followers._desc()
                if isinstance(self.followers, FollowerTable)
                else [f._desc() for f in self.followers]
            ),
            "graph": self.graph._desc(),
            "controller": self.controller.to_dict(),
            "trigger": self.trigger._desc(),
        }


def _set_path(data: dict[str, Any], path: str, value: Any) -> None:
    parts = path.split(".")
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        match = _FOLLOWER_PATH.fullmatch(part)
        if match and depth == 0:
            k = int(match.group(1))
            if not 1 <= k <= len(data["followers"]):
                raise config_error(path, f"{path}: no follower {k} (followers are 1..{len(data['followers'])})")
            key_node, key = data["followers"], k - 1
        elif isinstance(node, dict) and (part in node or (last and depth > 0)):
            key_node, key = node, part
        elif isinstance(node, dict) and depth > 0 and not last:
            node[part] = {}
            key_node, key = node, part
        else:
            raise config_error(path, f"cannot override {path!r}: no key {part!r} in the scenario")
        if last:
            key_node[key] = value
        else:
            node = key_node[key]
