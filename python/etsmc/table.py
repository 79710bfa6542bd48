"""Followers as columns: a few kinds and O(N) numbers, the form of large swarms.

A :class:`FollowerTable` stands wherever a list of :class:`~etsmc.Follower` does
(``Scenario.followers``): it is a read-only sequence of followers, built on demand from
its columns, but it holds one :class:`FollowerKind` per kind (dynamics, disturbance,
trigger) and numpy arrays of the kind, initial state and offset of every follower. A
10^6-follower scenario is then tens of megabytes instead of a million objects, and it
reaches the compiled module as arrays (no Python object per follower).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from etsmc import _schema

if TYPE_CHECKING:
    from etsmc.scenario import Follower, Trigger

__all__ = ["FollowerKind", "FollowerTable"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class FollowerKind:
    """What the followers of one kind share: ``fi(t, x)``, ``di(t)`` and the trigger.

    ``dynamics`` is one expression (m = 1) or a list of m; ``disturbance`` one expression
    for every component or a list of m; ``trigger``, if given, replaces the scenario's
    for the followers of this kind. Stored as tuples of m entries.

    Examples
    --------
    >>> FollowerKind(dynamics=["x[1]", "-x[0]"]).disturbance
    ('0', '0')
    """

    dynamics: tuple[str, ...]
    disturbance: tuple[str, ...] = "0"  # type: ignore[assignment]  # normalized to m entries
    trigger: Trigger | None = None

    def __post_init__(self) -> None:
        from etsmc.scenario import Trigger

        dyn = self.dynamics
        m = 1 if isinstance(dyn, str) else len(_schema.sequence(dyn, "dynamics", "an expression or a list of them"))
        object.__setattr__(self, "dynamics", _schema.expressions(dyn, "dynamics", m, broadcast=False))
        object.__setattr__(
            self, "disturbance", _schema.expressions(self.disturbance, "disturbance", m, broadcast=True)
        )
        if self.trigger is not None and not isinstance(self.trigger, Trigger):
            raise _schema.fail("trigger", f"expected a Trigger or None, got {_schema.describe(self.trigger)}")

    @property
    def m(self) -> int:
        """State dimension."""
        return len(self.dynamics)

    def _desc(self) -> dict[str, Any]:
        return {
            "dynamics": list(self.dynamics),
            "disturbance": list(self.disturbance),
            "trigger": None if self.trigger is None else self.trigger._desc(),
        }


def _column(value: Any, field: str, n: int, m: int) -> np.ndarray:
    """An (N, m) read-only float64 copy of a number, N numbers (m = 1) or N x m."""
    try:
        a = np.array(value, dtype=np.float64)  # a copy: the caller's array stays theirs
    except (TypeError, ValueError):
        raise _schema.fail(field, f"expected numbers, got {_schema.describe(value)}") from None
    if a.ndim == 0:
        a = np.full((n, m), float(a))
    elif a.ndim == 1 and m == 1:
        a = a.reshape(-1, 1)
    if a.shape != (n, m):
        raise _schema.fail(field, f"needs shape (N, m) = ({n}, {m}), got {a.shape}")
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


class FollowerTable(Sequence["Follower"]):
    """Followers 1..N of a few kinds, as columns (the O(N) form of ``Scenario.followers``).

    Parameters
    ----------
    kinds : sequence of FollowerKind
        The kinds, numbered 0, 1, ... in order; all of one state dimension m.
    kind : array-like of int, shape (N,)
        The kind of each follower.
    x0 : array-like, shape (N, m) (or (N,) when m = 1)
        Initial states.
    offset : number or array-like, shape (N, m) (or (N,) when m = 1)
        Formation offsets ``alpha_i`` [0].

    Indexing gives :class:`~etsmc.Follower` objects (made on demand), so code written
    for a list of followers reads a table too; the columns are read-only numpy copies
    (``kind`` uint32, ``x0`` and ``offset`` float64 of shape (N, m)). A table equals
    the tuple of the followers it stands for (and hashes like it), and any table
    standing for the same followers.

    Examples
    --------
    >>> t = FollowerTable(kinds=[FollowerKind(dynamics="-x"), FollowerKind(dynamics="sin(x)")],
    ...                   kind=[0, 1, 1], x0=[1.0, 2.0, 3.0])
    >>> len(t), t.m, t[2].dynamics, t[2].x0
    (3, 1, ('sin(x)',), (3.0,))
    """

    __slots__ = ("kind", "kinds", "offset", "x0")

    kinds: tuple[FollowerKind, ...]
    kind: np.ndarray
    x0: np.ndarray
    offset: np.ndarray

    def __init__(self, *, kinds: Sequence[FollowerKind], kind: Any, x0: Any, offset: Any = 0.0) -> None:
        kinds = tuple(_schema.sequence(kinds, "followers.kinds", "a list of FollowerKind"))
        if not kinds:
            raise _schema.fail("followers.kinds", "at least one kind is required")
        for q, k in enumerate(kinds):
            if not isinstance(k, FollowerKind):
                raise _schema.fail(f"followers.kinds[{q}]", f"expected a FollowerKind, got {_schema.describe(k)}")
            if k.m != kinds[0].m:
                raise _schema.fail(
                    f"followers.kinds[{q}].dynamics", f"has m = {k.m}, but kind 0 has m = {kinds[0].m}"
                )
        m = kinds[0].m
        ks = np.asarray(kind)
        if ks.ndim != 1 or (ks.size and ks.dtype.kind not in "iu"):
            raise _schema.fail("followers.kind", f"expected N integers, got {_schema.describe(kind)}")
        if ks.size == 0:
            raise _schema.fail("followers.kind", "at least one follower is required")
        bad = np.flatnonzero((ks < 0) | (ks >= len(kinds)))
        if bad.size:
            i = int(bad[0])
            raise _schema.fail(
                f"followers[{i + 1}].kind",
                f"kind {int(ks[i])} does not exist: there are {len(kinds)} kinds (0..{len(kinds) - 1})",
            )
        ks = ks.astype(np.uint32)
        ks.flags.writeable = False
        n = ks.size
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "kind", ks)
        object.__setattr__(self, "x0", _column(x0, "followers.x0", n, m))
        object.__setattr__(self, "offset", _column(offset, "followers.offset", n, m))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"FollowerTable is immutable: cannot set {name!r}")

    @property
    def m(self) -> int:
        """State dimension."""
        return self.kinds[0].m

    def __len__(self) -> int:
        return int(self.kind.size)

    @overload
    def __getitem__(self, index: int) -> Follower: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Follower, ...]: ...
    def __getitem__(self, index: int | slice) -> Follower | tuple[Follower, ...]:
        if isinstance(index, slice):
            return tuple(self[i] for i in range(*index.indices(len(self))))
        from etsmc.scenario import Follower

        i = range(len(self))[index]  # IndexError, negative indices
        k = self.kinds[int(self.kind[i])]
        return Follower(
            dynamics=k.dynamics,
            x0=tuple(self.x0[i].tolist()),
            offset=tuple(self.offset[i].tolist()),
            disturbance=k.disturbance,
            trigger=k.trigger,
        )

    def __iter__(self) -> Iterator[Follower]:
        return (self[i] for i in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, FollowerTable):
            if self.kinds == other.kinds and len(set(self.kinds)) == len(self.kinds):
                return (
                    np.array_equal(self.kind, other.kind)
                    and np.array_equal(self.x0, other.x0)
                    and np.array_equal(self.offset, other.offset)
                )
            return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))
        if isinstance(other, tuple):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    def __hash__(self) -> int:
        # The hash of the equal tuple of followers: it makes the N Follower objects, so
        # hashing a large table is slow (nothing in etsmc hashes one).
        return hash(tuple(self))

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt through the constructor (the instance is immutable: no __setstate__).
        return (_table, (self.kinds, self.kind, self.x0, self.offset))

    def __repr__(self) -> str:
        return f"FollowerTable(N = {len(self)}, m = {self.m}, {len(self.kinds)} kinds)"

    def _desc(self) -> dict[str, Any]:
        return {
            "kinds": [k._desc() for k in self.kinds],
            "kind": self.kind,
            "x0": self.x0.reshape(-1),
            "offset": self.offset.reshape(-1),
        }


def _table(kinds: tuple[FollowerKind, ...], kind: np.ndarray, x0: np.ndarray, offset: np.ndarray) -> FollowerTable:
    """Unpickling: ``FollowerTable`` from its columns."""
    return FollowerTable(kinds=kinds, kind=kind, x0=x0, offset=offset)
