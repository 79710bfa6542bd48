"""Scenarios: the typed keyword API over the scenario format (docs/scenario.md).

The classes here hold a scenario and document it; they do not check it. Every key,
default, type and range is read and checked once, in Rust, when a :class:`Scenario` is
made (from keywords, a dict or a file); an error is a :class:`~etsmc.ConfigError`
whose ``.field`` (``followers[2].x0``) and ``.path`` (``("followers", 2, "x0")``) name
the value.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Mapping
from typing import Any

from etsmc import _etsmc, _toml
from etsmc._etsmc import AS_LIST, DEFAULTS
from etsmc.errors import EtsmcError, config_error
from etsmc.graph import Graph, GraphReport
from etsmc.parts import Controller, Follower, Leader, Trigger, _float
from etsmc.table import FollowerKind, FollowerTable

__all__ = ["Controller", "Follower", "Leader", "Scenario", "Trigger"]


def _empty(followers: Any) -> bool:
    """No followers (an empty tuple or table); False for anything else, a numpy array
    included (whose truth value is ambiguous): the reader names it."""
    return isinstance(followers, (tuple, FollowerTable)) and len(followers) == 0


def _followers_table(followers: Any) -> Any:
    return [] if _empty(followers) else _table_of(followers)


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


#: The keyword fields of a Scenario that are keys of ``[simulation]`` (the reader's list).
_FIELDS: tuple[str, ...] = tuple(_etsmc.SIMULATION_KEYS)

#: The keyword fields that are None until a located run fills in the reader's default:
#: ``method`` (which every run takes, and only a located one uses) and the keys only a
#: located run takes (the reader's list).
_LOCATED: tuple[str, ...] = ("method", *_etsmc.LOCATED_KEYS)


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
        kinds). A list given as Follower objects is a tuple (after
        :meth:`with_overrides` too: for a long one, the followers not overridden are
        your objects); a table, or a long list read from a dict or a file
        (:meth:`from_dict`, :meth:`from_toml`), is a :class:`~etsmc.FollowerTable`: a
        read-only sequence of Follower, equal to the tuple of them, written back by
        :meth:`to_dict` and :meth:`to_toml` as the table (docs/scenario.md, "The
        follower table (large swarms)").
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
    events : str
        ``sampled`` (triggers checked at the grid points, fixed-step RK4; the default)
        or ``located`` (each follower fires at the instant its trigger function crosses
        zero; README, "Sampled or located events").
    method, rtol, atol, event_tol : str, float
        Located runs: the integrator (``dopri5``, adaptive, the default; or ``rk4``
        with step ``dt``), its tolerances (1e-8, 1e-10) and how close an event time is
        to the true one (1e-10 s). None: the default.
    zeno_count, zeno_tol, on_zeno, zeno_dwell : int, float, str, float
        Located runs: a follower whose last ``zeno_count`` (50) inter-event times are
        all below ``zeno_tol`` (1e-9 s), or whose trigger still holds right after its
        own update, is Zeno; ``on_zeno`` says what then: ``error``
        (:class:`~etsmc.ZenoError`, the default), ``stop`` (the run ends there,
        ``result.zeno``) or ``regularize`` (a dwell time of ``zeno_dwell``, default
        ``dt``, from then on). None: the default.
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
    record_every: int = DEFAULTS["simulation.record_every"]
    record: str = DEFAULTS["simulation.record"]
    settle_tol: float = DEFAULTS["simulation.settle_tol"]
    events: str = DEFAULTS["simulation.events"]
    method: str | None = None
    rtol: float | None = None
    atol: float | None = None
    event_tol: float | None = None
    zeno_count: int | None = None
    zeno_tol: float | None = None
    on_zeno: str | None = None
    zeno_dwell: float | None = None
    definitions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    _spec: Any = dataclasses.field(default=None, init=False, repr=False, compare=False)
    # What the spec was read from: a scenario dict and the overrides applied to it since
    # (the dict holds the numpy columns of a table by reference, not a copy).
    _source: Any = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.followers, FollowerTable) and isinstance(self.followers, (list, tuple)):
            object.__setattr__(self, "followers", tuple(self.followers))
        object.__setattr__(self, "t_end", _float(self.t_end))
        object.__setattr__(self, "dt", _float(self.dt))
        object.__setattr__(self, "settle_tol", _float(self.settle_tol))
        if isinstance(self.definitions, Mapping):
            object.__setattr__(self, "definitions", dict(self.definitions))
        grouped = _grouped(self.followers)
        # A located run with defaults to fill in needs the reader's canonical form too:
        # the same one read gives both.
        canonical = self.events == "located" and any(getattr(self, k) is None for k in _LOCATED)
        try:
            data = self.to_dict(followers=grouped)
            spec, c = _read(data, canonical)
        except EtsmcError:
            if grouped is None:
                raise
            # Name the follower at fault as the list does (a kind's field otherwise).
            data = self.to_dict()
            spec, c = _read(data, canonical)
        object.__setattr__(self, "_spec", spec)
        object.__setattr__(self, "_source", (data, []))
        if c is not None:
            # The reader's defaults, so that the scenario equals the one read back from
            # its file (zeno_dwell stays None: it follows dt).
            for k in _LOCATED:
                if getattr(self, k) is None:
                    object.__setattr__(self, k, c["simulation"].get(k))

    @classmethod
    def _from_spec(
        cls, spec: Any, c: Mapping[str, Any], source: Any, keep: tuple[Any, Any] | None = None
    ) -> Scenario:
        """The typed scenario of a validated spec and its canonical form ``c`` (no second
        check), read from ``source``; ``keep`` is ``(followers, graph)`` to reuse where
        the spec has the same ones (None: made from ``c``)."""
        out = cls.__new__(cls)
        sim = c["simulation"]
        fields: dict[str, Any] = {
            "leader": Leader(**c["leader"]),
            "controller": Controller(**c["controller"]),
            "trigger": Trigger(**c["trigger"]),
            "definitions": c["definitions"],
            **sim,
        }
        keep_followers, keep_graph = keep if keep is not None else (None, None)
        fields["followers"] = _followers(c["followers"]) if keep_followers is None else keep_followers
        fields["graph"] = Graph._canonical(c["graph"]) if keep_graph is None else keep_graph
        for name, value in fields.items():
            object.__setattr__(out, name, value)
        object.__setattr__(out, "_spec", spec)
        object.__setattr__(out, "_source", source)
        return out

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled by its fields and its source (the compiled spec is made again when
        # unpickled; the source keeps the overrides applied since, and the fields say
        # what it says: a follower's trigger without a rule, which follows the
        # scenario's, is a Trigger with ``own``).
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        return (_rebuild, (fields, self._source))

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
        ('simulation', 'dtt') simulation.dtt: unknown key 'dtt' in [simulation]; expected one of ['t_end', 'dt', 'record_every', 'record', 'settle_tol', 'events', 'method', 'rtol', 'atol', 'event_tol', 'zeno_count', 'zeno_tol', 'on_zeno', 'zeno_dwell']
        """
        # Read in Rust, a long list of followers grouped into kinds; the scenario keeps the
        # tree that was read, made anew (the caller's dict stays theirs).
        spec, c, source = _etsmc.Spec.load(data)
        return cls._from_spec(spec, c, (source, []))

    def to_dict(self, *, followers: Any = None) -> dict[str, Any]:
        """The structure of a scenario file, every default written out (``followers``:
        that table instead of this scenario's followers).

        A follower's own trigger with its ``rule`` is written in full, one that follows
        the scenario's ``[trigger]`` (:attr:`Trigger.own`) as the keys it sets, so
        ``Scenario.from_dict(s.to_dict()) == s`` and both take a later ``trigger.*``
        override alike; a :class:`~etsmc.FollowerTable` and
        :class:`~etsmc.EdgeColumns` are written as their columns (numpy arrays).
        """
        return {
            "simulation": {k: getattr(self, k) for k in _FIELDS if getattr(self, k) is not None},
            "definitions": _table_of(self.definitions),
            "graph": _table_of(self.graph),
            "leader": _table_of(self.leader),
            "followers": followers if followers is not None else _followers_table(self.followers),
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
        ``trigger.*`` changes; one without a rule (:attr:`Trigger.own`) keeps its own
        keys and takes the others from the changed trigger. A derived scenario keeps the
        overrides that made it, less those a later one replaces: a chain of calls that
        sets one key again and again keeps one (a follower's or the leader's keys are
        all kept).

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
        keys = [k for k, _ in items]
        data, prior = self._source
        # Every override of this call is read after those kept before it (so each is
        # checked where it stands); the derived scenario keeps them less those replaced.
        applied = [*prior, *items]
        spec, c = _etsmc.Spec.read(data, applied)
        heads = {_head(k) for k in keys}
        # A follower's trigger without a rule follows the scenario's: a trigger override
        # changes it (the spec read it again; the typed followers are made again too).
        own = "trigger" in heads and _etsmc.Spec.follows_trigger(data, applied)
        followers = _kept_followers(self.followers, keys, own, c["followers"])
        graph = None if "graph" in heads else self.graph
        return Scenario._from_spec(spec, c, (data, _superseded_dropped(applied)), keep=(followers, graph))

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
        return GraphReport._from_raw(_etsmc.check(*self._source))


def _override_items(overrides: Mapping[str, Any] | None, kw: Mapping[str, Any]) -> list[tuple[Any, Any]]:
    """``(path, value)`` pairs for the compiled module: keyword names with ``__`` for
    the dot, objects as their tables."""
    if overrides is not None and not isinstance(overrides, Mapping):
        raise config_error("overrides", f"overrides: expected a dict of key: value, got {type(overrides).__name__}")
    items = {**(overrides or {}), **{k.replace("__", "."): v for k, v in kw.items()}}
    for k in items:
        if not isinstance(k, str):
            raise config_error("overrides", f"overrides: keys are strings such as 'controller.K', got {k!r:.60}")
    return [(k, _table_of(v)) for k, v in items.items()]


def _read(data: Any, canonical: bool) -> tuple[Any, Any]:
    """The spec of ``data``, and its canonical form when asked (None otherwise: writing
    it costs a conversion)."""
    return _etsmc.Spec.read(data) if canonical else (_etsmc.Spec(data), None)


def _head(key: str) -> str:
    """The first key of an override's path (``followers`` of ``followers[2].x0``)."""
    return key.split(".")[0].split("[")[0]


def _path_of(key: str) -> tuple[str, ...] | None:
    """An override's key as its segments, a ``[simulation]`` short name as its full path
    (``dt`` -> ``simulation``, ``dt``); None for a key of another form (kept as it is)."""
    if not _KEY.fullmatch(key):
        return None
    segments = tuple(_SEGMENT.findall(key))
    return ("simulation", *segments) if segments[0] in _FIELDS else segments


_KEY = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")
_SEGMENT = re.compile(r"[A-Za-z_]\w*|\[\d+\]")


#: The sections whose overrides a chain keeps all (:func:`_superseded_dropped`).
_ALWAYS_KEPT = ("followers", "leader")


def _superseded_dropped(items: list[tuple[Any, Any]]) -> list[tuple[Any, Any]]:
    """The overrides a derived scenario keeps, in order, without those a later one
    replaces (a later key at the same path or at a table above it: ``controller.K``
    after ``controller.K`` or before ``controller``), so that a chain of
    ``with_overrides`` keeps as many as it set distinct keys, not one per call. The
    tree they give is the same: a value set at a path erases everything set under it
    before, and what is set under it later is kept. Overrides of the followers and of
    the leader are all kept: one follower's override of a table adds a kind (dropping
    one would change the kinds), and a follower's override reads the state dimension
    from the leader's ``x0`` as it is then. Only overrides that were read (checked) in
    this order are given here."""
    paths = [_path_of(k) for k, _ in items]
    kept = []
    for i, (item, p) in enumerate(zip(items, paths, strict=True)):
        replaced = (
            p is not None
            and p[0] not in _ALWAYS_KEPT
            and any(q is not None and p[: len(q)] == q for q in paths[i + 1 :])
        )
        if not replaced:
            kept.append(item)
    return kept


_GROUP_MIN: int = _etsmc.GROUP_MIN
"""Lists of at least this many followers are read as a table of kinds (faster): of
Follower objects here, of dicts (``from_dict``, files) in Rust."""


def _grouped(followers: Any) -> dict[str, Any] | None:
    """A long list of followers as the table of columns it stands for: followers with
    equal dynamics, disturbance and trigger share a kind (grouped in Rust, without an
    object per follower). None for a short list, a table, or a list with anything the
    table cannot hold (the reader then reads the list and names what it refuses).

    The table is marked ``AS_LIST: True``: overrides treat it as the list it stands for
    (a follower's keys and no ``kind``, the list's messages), as they treat a short
    list (docs/scenario.md, "Overrides and sweeps")."""
    if not isinstance(followers, tuple) or len(followers) < _GROUP_MIN:
        return None
    try:
        rows = [f._row for f in followers]
    except AttributeError:  # not all Follower objects: the reader names what it refuses
        return None
    got = _etsmc.group_followers(rows)
    if got is None:
        return None
    kinds, (kind, x0_column, offset_column) = got
    table = [FollowerKind(dynamics=d, disturbance=s, trigger=t).to_dict() for d, s, t in kinds]
    return {"kinds": table, "kind": kind, "x0": x0_column, "offset": offset_column, AS_LIST: True}


def _kept_followers(old: Any, keys: list[str], own: bool, c: Any) -> Any:
    """The followers of a scenario after overrides at ``keys`` (``own``: a trigger
    override, which changes the followers whose trigger follows the scenario's), or None
    to make them from the canonical form ``c``. Overrides of other keys keep them as
    they are; a tuple read as a table (a long list) stays a tuple, only the followers
    overridden one by one
    (``followers[i]...``) replaced, by those of ``c``'s table (no object made for the
    others). Whole followers replaced give what the new value gives."""
    touched = [k for k in keys if _head(k) == "followers"]
    if not touched and not own:
        return old
    if not isinstance(old, tuple) or not isinstance(c, Mapping):
        return None
    changed = set()
    for k in touched:
        path = _path_of(k)
        if path is None or len(path) < 2 or not path[1].startswith("["):
            return None
        changed.add(int(path[1][1:-1]) - 1)
    if own:
        changed.update(i for i, f in enumerate(old) if getattr(f.trigger, "own", None) is not None)
    table = _followers(c)
    out = list(old)
    for i in changed:
        out[i] = table[i]
    return tuple(out)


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


def _rebuild(fields: dict[str, Any], source: Any = None) -> Scenario:
    """Unpickling: a scenario from its fields (and the source it was read from)."""
    out = Scenario(**fields)
    if source is not None:
        object.__setattr__(out, "_source", source)
    return out
