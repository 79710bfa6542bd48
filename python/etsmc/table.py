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
from typing import Any, overload

import numpy as np

from etsmc import _etsmc
from etsmc._arrays import float_column, index_column
from etsmc._columns import TupleColumns
from etsmc._etsmc import DEFAULTS
from etsmc.errors import config_error
from etsmc.parts import Follower, Trigger

__all__ = ["FollowerKind", "FollowerTable"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class FollowerKind:
    """What the followers of one kind share: ``fi(t, x)``, ``di(t)`` and the trigger.

    ``dynamics`` is one expression (m = 1) or a list of m; ``disturbance`` one expression
    for every component or a list of m; ``trigger``, if given, replaces the scenario's
    for the followers of this kind (or, with ``own``, sets those keys of it:
    :class:`~etsmc.Trigger`). Stored as tuples of m entries.

    Examples
    --------
    >>> FollowerKind(dynamics=["x[1]", "-x[0]"]).disturbance
    ('0', '0')
    """

    dynamics: tuple[str, ...]
    disturbance: tuple[str, ...] = DEFAULTS["agent.disturbance"]  # normalized to m entries
    trigger: Trigger | None = None

    def __post_init__(self) -> None:
        if isinstance(self.dynamics, str):
            object.__setattr__(self, "dynamics", (self.dynamics,))
        elif isinstance(self.dynamics, (list, tuple)):
            object.__setattr__(self, "dynamics", tuple(self.dynamics))
        if isinstance(self.disturbance, str):
            object.__setattr__(self, "disturbance", (self.disturbance,) * self.m)
        elif isinstance(self.disturbance, (list, tuple)):
            object.__setattr__(self, "disturbance", tuple(self.disturbance))

    @property
    def m(self) -> int:
        """State dimension."""
        return len(self.dynamics) if isinstance(self.dynamics, tuple) else 1

    def to_dict(self) -> dict[str, Any]:
        """The kind's table in a follower table (docs/scenario.md)."""
        out: dict[str, Any] = {
            "dynamics": list(self.dynamics) if isinstance(self.dynamics, tuple) else self.dynamics,
            "disturbance": list(self.disturbance) if isinstance(self.disturbance, tuple) else self.disturbance,
        }
        if self.trigger is not None:
            out["trigger"] = self.trigger.to_dict() if hasattr(self.trigger, "to_dict") else self.trigger
        return out


def _fail(field: str, problem: str) -> Exception:
    return config_error(field, f"{field}: {problem}")


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class FollowerTable(TupleColumns["Follower"]):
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
        if not isinstance(kinds, (list, tuple)):
            raise _fail("followers.kinds", f"expected a list of FollowerKind, got {kinds!r:.60}")
        for q, k in enumerate(kinds):
            if not isinstance(k, FollowerKind):
                raise _fail(f"followers.kinds[{q}]", f"expected a FollowerKind, got {k!r:.60}")
        kinds = tuple(kinds)
        m = kinds[0].m if kinds else 1
        # Read and checked by the reader, as a scenario's table is (its messages): the
        # kinds' dynamics and disturbance (m expressions each) and the columns.
        ks, x0_col, offset_col = _etsmc.follower_columns(
            [k.to_dict() for k in kinds], m, index_column(kind), float_column(x0, m), float_column(offset, m)
        )
        n = ks.size
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "kind", _frozen(ks))
        object.__setattr__(self, "x0", _frozen(x0_col.reshape(n, m)))
        object.__setattr__(self, "offset", _frozen(offset_col.reshape(n, m)))

    @classmethod
    def _trusted(
        cls, kinds: Sequence[FollowerKind], kind: np.ndarray, x0: np.ndarray, offset: np.ndarray
    ) -> FollowerTable:
        """A table of the columns the reader made (uint32 ``kind``, flat float64 ``x0``
        and ``offset``, its own arrays), not read again."""
        t = cls.__new__(cls)
        kinds = tuple(kinds)
        n, m = kind.size, kinds[0].m
        object.__setattr__(t, "kinds", kinds)
        object.__setattr__(t, "kind", _frozen(kind))
        object.__setattr__(t, "x0", _frozen(x0.reshape(n, m)))
        object.__setattr__(t, "offset", _frozen(offset.reshape(n, m)))
        return t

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
            return self._equals_items(other)
        if isinstance(other, tuple):
            return self._equals_items(other)
        return NotImplemented

    __hash__ = TupleColumns.__hash__

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt through the constructor (the instance is immutable: no __setstate__).
        return (_table, (self.kinds, self.kind, self.x0, self.offset))

    def __repr__(self) -> str:
        return f"FollowerTable(N = {len(self)}, m = {self.m}, {len(self.kinds)} kinds)"

    def _table(self) -> dict[str, Any]:
        """The followers' table of columns (docs/scenario.md): x0 and offset flat."""
        return {
            "kinds": [k.to_dict() for k in self.kinds],
            "kind": self.kind,
            "x0": self.x0.reshape(-1),
            "offset": self.offset.reshape(-1),
        }


def _table(kinds: tuple[FollowerKind, ...], kind: np.ndarray, x0: np.ndarray, offset: np.ndarray) -> FollowerTable:
    """Unpickling: ``FollowerTable`` from its columns."""
    return FollowerTable(kinds=kinds, kind=kind, x0=x0, offset=offset)
