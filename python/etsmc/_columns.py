"""What a read-only sequence held as numpy columns (a follower table, edge columns)
shares: it stands for the tuple of its items, equal to that tuple and hashed like it,
and it is immutable."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeVar

T = TypeVar("T")


class TupleColumns(Sequence[T]):
    """A read-only sequence of items made on demand from columns, standing for the tuple
    of its items."""

    __slots__ = ()

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable: cannot set {name!r}")

    def _equals_items(self, other: Sequence[Any]) -> bool:
        """Item by item (the slow path: it makes every item)."""
        return len(other) == len(self) and all(a == b for a, b in zip(self, other, strict=True))

    def __hash__(self) -> int:
        # The hash of the equal tuple of items: it makes them all, so hashing a large one
        # is slow (nothing in etsmc hashes one).
        return hash(tuple(self))
