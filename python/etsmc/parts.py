"""The parts of a scenario: the trigger, the control law, the leader and the followers.

Typed holders of values, documented here and checked by the scenario's reader in Rust
when a :class:`~etsmc.Scenario` is made of them (docs/scenario.md).
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Mapping
from typing import Any

from etsmc._etsmc import DEFAULTS

__all__ = ["Controller", "Follower", "Leader", "Trigger"]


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
    own : tuple of str or None
        A follower's (or a kind's) trigger read from a table without ``rule`` follows
        the scenario's ``[trigger]`` (docs/scenario.md, "A follower's own trigger"):
        ``own`` are the keys that table set, and the other fields show the scenario's
        values as they were read. :meth:`to_dict` writes only the keys in ``own``, so
        the trigger keeps following ``[trigger]`` (a later ``trigger.*`` override
        changes the others); a trigger that sets the same numbers with its rule
        (``own=None``, the default) is another trigger, and ``==`` tells them apart.
        A field changed outside ``own`` is not written: add its key to ``own``, or set
        ``own=None`` for a trigger of its own in full.

    Examples
    --------
    >>> Trigger.periodic(1e-3)
    Trigger(rule='periodic', params={'h': 0.001}, signal='tracking', mode=None, min_interval=0.0, max_interval=inf)
    >>> Trigger.static(0.01, signal="sigma").params
    {'c0': 0.01}
    >>> Trigger.static(0.01, own=("c0",)).to_dict()
    {'c0': 0.01}
    """

    rule: str
    params: Mapping[str, float] = dataclasses.field(default_factory=dict)
    signal: str = DEFAULTS["trigger.signal"]
    mode: str | None = None
    min_interval: float = DEFAULTS["trigger.min_interval"]
    max_interval: float = DEFAULTS["trigger.max_interval"]
    own: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.params, Mapping):
            object.__setattr__(self, "params", {k: _float(v) for k, v in self.params.items()})
        object.__setattr__(self, "min_interval", _float(self.min_interval))
        object.__setattr__(self, "max_interval", _float(self.max_interval))
        if isinstance(self.own, list):
            object.__setattr__(self, "own", tuple(self.own))

    def __hash__(self) -> int:
        try:
            params = tuple(sorted(self.params.items())) if isinstance(self.params, Mapping) else self.params
            return hash((self.rule, params, self.signal, self.mode, self.min_interval, self.max_interval, self.own))
        except TypeError:  # values the reader would refuse (a list, keys of mixed types): hashed as shown
            return hash(repr(self))

    def __repr__(self) -> str:
        # The dataclass's, with ``own`` shown only for a trigger that follows [trigger].
        shown = [f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self) if f.name != "own"]
        if self.own is not None:
            shown.append(f"own={self.own!r}")
        return f"{type(self).__name__}({', '.join(shown)})"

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
        """The ``[trigger]`` table: ``rule``, the parameters, then the options; of a
        trigger that follows the scenario's (``own`` given), only the keys in ``own``."""
        params = dict(self.params) if isinstance(self.params, Mapping) else {"params": self.params}
        out: dict[str, Any] = {"rule": self.rule, **params, "signal": self.signal}
        if self.mode is not None:
            out["mode"] = self.mode
        out["min_interval"] = self.min_interval
        out["max_interval"] = self.max_interval
        if self.own is None:
            return out
        if not isinstance(self.own, tuple) or not all(isinstance(k, str) for k in self.own):
            return {"own": self.own}  # not keys: the reader names it
        return {k: out.get(k) for k in self.own}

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
    disturbance: tuple[str, ...] = DEFAULTS["agent.disturbance"]  # normalized to m entries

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
    scenario's trigger for this follower (or, with ``own``, sets those keys of it:
    :class:`Trigger`).

    Examples
    --------
    >>> f = Follower(dynamics="0.1*sin(x)", x0=10, offset=2)
    >>> f.offset, f.trigger
    ((2.0,), None)
    """

    offset: tuple[float, ...] = DEFAULTS["followers.offset"]  # normalized to m entries
    trigger: Trigger | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "offset", _floats(self.offset, self.m))
        # The fields a long list of followers is grouped by, read in one attribute
        # (``_grouped`` in scenario.py: five reads per follower cost five times as much).
        object.__setattr__(self, "_row", (self.dynamics, self.disturbance, self.trigger, self.x0, self.offset))

    def to_dict(self) -> dict[str, Any]:
        """One ``[[followers]]`` table (with its ``trigger`` table, if any)."""
        out = super().to_dict()
        out["offset"] = _one_or_list(self.offset)
        if self.trigger is not None:
            out["trigger"] = self.trigger.to_dict() if hasattr(self.trigger, "to_dict") else self.trigger
        return out
