"""The communication graph among the followers and the leader's pinning gains."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from etsmc import _etsmc
from etsmc._arrays import float_column, index_column
from etsmc._columns import TupleColumns
from etsmc.errors import config_error

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["EdgeColumns", "Graph", "GraphReport"]


class EdgeColumns(TupleColumns[tuple[int, int, float]]):
    """Edges ``(i, j, a_ij)`` as three read-only numpy columns, for large graphs.

    A read-only sequence of ``(i, j, a_ij)`` tuples (made on demand) that holds the
    receivers ``i`` and senders ``j`` (followers 1..N) as uint32 arrays and the weights
    as a float64 array: 16 bytes per edge, and it reaches the compiled module without a
    Python object per edge. The scenario's reader reads them when they are made
    (integers from 1, numbers, one length: a scenario's edge columns, with its
    messages); the numbers up to N and the weights are checked when a graph holds them.
    It equals (and hashes like) the tuple of its edges.

    Examples
    --------
    >>> e = EdgeColumns([2, 3], [1, 1], [1.0, 0.5])
    >>> len(e), e[1], list(e) == [(2, 1, 1.0), (3, 1, 0.5)]
    (2, (3, 1, 0.5), True)
    """

    __slots__ = ("i", "j", "w")

    i: np.ndarray
    j: np.ndarray
    w: np.ndarray

    def __init__(self, i: Any, j: Any, w: Any) -> None:
        # Read and checked by the reader, as a scenario's edge columns are (its messages).
        cols = _etsmc.edge_columns(index_column(i), index_column(j), float_column(w))
        for name, a in zip(("i", "j", "w"), cols, strict=True):
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return int(self.i.size)

    @overload
    def __getitem__(self, index: int) -> tuple[int, int, float]: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[tuple[int, int, float], ...]: ...
    def __getitem__(self, index: int | slice) -> Any:
        if isinstance(index, slice):
            return tuple(self[k] for k in range(*index.indices(len(self))))
        k = range(len(self))[index]
        return (int(self.i[k]), int(self.j[k]), float(self.w[k]))

    def __iter__(self) -> Iterator[tuple[int, int, float]]:
        return zip(self.i.tolist(), self.j.tolist(), self.w.tolist(), strict=True)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, EdgeColumns):
            return all(np.array_equal(getattr(self, c), getattr(other, c)) for c in ("i", "j", "w"))
        if isinstance(other, tuple):
            return self._equals_items(other)
        return NotImplemented

    __hash__ = TupleColumns.__hash__

    def __reduce__(self) -> tuple[Any, ...]:
        return (EdgeColumns, (self.i, self.j, self.w))

    def __repr__(self) -> str:
        return f"EdgeColumns({len(self)} edges)"


def _checked(graph: Graph) -> Graph:
    """``graph``, its ``[graph]`` table read by the reader (types, shapes, follower
    numbers from 1; the weights and the numbers up to N when a scenario holds it)."""
    _etsmc.check_graph(graph.to_dict())
    return graph


def _floats(value: Any) -> Any:
    """A list of numbers as a tuple of floats; anything else as it is (for the reader)."""
    if hasattr(value, "tolist") and not isinstance(value, str):
        value = value.tolist()
    if isinstance(value, (list, tuple)) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < 1e308 for v in value
    ):
        return tuple(float(v) for v in value)
    return value


def _shared_floats(values: Any) -> tuple[float, ...]:
    """``tuple(values)`` with one float object per distinct value (a large swarm's pinning
    is mostly zeros: 8 bytes per follower instead of 32)."""
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    if a.size < 1024 or np.signbit(a).any() or np.isnan(a).any():
        return tuple(a.tolist())  # small, or values np.unique would merge (-0.0, NaNs)
    distinct, index = np.unique(a, return_inverse=True)
    if distinct.size > a.size // 2:
        return tuple(a.tolist())
    objs = distinct.tolist()
    return tuple(map(objs.__getitem__, index.tolist()))


@dataclasses.dataclass(frozen=True, eq=False)
class Graph:
    """Who listens to whom: followers 1..N and the leader (node 0).

    A follower ``i`` receives from follower ``j`` with weight ``a_ij > 0``
    and from the leader with its pinning gain ``b_i``. Give the
    adjacency densely (``adjacency``, N x N among followers) or as an edge list
    (``edges``, ``(i, j, a_ij)`` with followers numbered 1..N), not both; with
    neither, the followers only listen to the leader. The ``from_*`` constructors read
    the ``[graph]`` they make with the scenario's reader (types, shapes, follower
    numbers from 1), so a bad one fails where it is written; the weights, the numbers
    up to N, self-loops and edges given twice are checked when a scenario holds the
    graph, reachability by :meth:`etsmc.Scenario.check` (all of it in Rust; the class
    itself holds what it is given).

    Edge direction, one convention for every constructor
    ------------------------------------------------------
    - ``(i, j, a_ij)`` (:meth:`from_edges`, ``edges``, and the columns ``i, j, w`` of
      :meth:`from_arrays`): follower **i receives from** follower **j** (``j`` is the
      sender). Followers are numbered from 1; node 0 is the leader, whose gains are
      ``pinning``, never an edge.
    - ``adjacency[i-1][j-1] = a_ij`` (:meth:`from_adjacency`): row = receiver.
    - A directed networkx edge ``(j, i)`` (:meth:`from_networkx`, :meth:`to_networkx`)
      points along the information flow, from sender ``j`` to receiver ``i``; an edge
      ``(0, i)`` is the pinning gain ``b_i``.
    - An undirected networkx graph means both directions: an edge ``{i, j}`` between
      followers is ``a_ij = a_ji = w``, an edge ``{0, i}`` pins follower ``i``
      (``b_i = w``); the leader still receives from nobody.

    Two graphs compare equal (and hash alike) when they describe the same topology,
    whichever constructor built them: the same pinning gains and the same edge set, as
    sorted ``(i, j, a_ij)`` with zero weights dropped. An edge given twice is refused by
    the scenario's reader, so such a graph equals only a graph given the same way (not
    the graph of the summed weight).

    Parameters
    ----------
    pinning : sequence of float
        ``b_1 .. b_N``.
    adjacency : sequence of sequences of float, optional
        ``adjacency[i-1][j-1] = a_ij``.
    edges : sequence of (int, int, float), or EdgeColumns, optional
        ``(i, j, a_ij)``: follower ``i`` receives from follower ``j``; an
        :class:`EdgeColumns` (numpy columns, see :meth:`from_arrays`) is kept as it is.

    Examples
    --------
    >>> import numpy as np
    >>> g = Graph.from_adjacency(np.array([[0, 1], [0, 0]]), pinning=[0, 1])
    >>> g.n
    2
    >>> Graph.from_edges([(1, 2, 1.0)], pinning=[0, 1]).to_adjacency().tolist()
    [[0.0, 1.0], [0.0, 0.0]]
    """

    pinning: tuple[float, ...]
    adjacency: tuple[tuple[float, ...], ...] | None = None
    edges: tuple[tuple[int, int, float], ...] | EdgeColumns | None = None

    def __post_init__(self) -> None:
        # Normalized where that is plain (numbers to floats, rows to tuples); checked by
        # the scenario's reader, which names what it refuses.
        if not (isinstance(self.pinning, tuple) and all(type(b) is float for b in self.pinning)):
            object.__setattr__(self, "pinning", _floats(self.pinning))
        if self.adjacency is not None:
            rows = self.adjacency.tolist() if hasattr(self.adjacency, "tolist") else self.adjacency
            if isinstance(rows, (list, tuple)):
                object.__setattr__(self, "adjacency", tuple(_floats(r) for r in rows))
        if self.edges is not None and not isinstance(self.edges, EdgeColumns):
            edges = self.edges.tolist() if hasattr(self.edges, "tolist") else self.edges
            if isinstance(edges, (list, tuple)) and all(isinstance(e, (list, tuple)) for e in edges):
                object.__setattr__(self, "edges", tuple(tuple(e) for e in edges))

    @property
    def n(self) -> int:
        """Number of followers N."""
        return len(self.pinning)

    def _edge_set(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The normalized edges: ``(i, j, a_ij)`` sorted by ``(i, j)``, zero weights
        dropped (the key of ``==`` and ``hash``). ``ValueError`` for an edge given twice:
        the reader refuses it, so such a graph equals only one given the same way."""
        if self.adjacency is not None:
            a = np.asarray(self.adjacency, dtype=np.float64).reshape(self.n, self.n)
            r, c = np.nonzero(a)
            i, j, w = r.astype(np.int64) + 1, c.astype(np.int64) + 1, a[r, c]
        elif isinstance(self.edges, EdgeColumns):
            i, j, w = self.edges.i.astype(np.int64), self.edges.j.astype(np.int64), self.edges.w
        elif self.edges:
            i = np.array([e[0] for e in self.edges], dtype=np.int64)
            j = np.array([e[1] for e in self.edges], dtype=np.int64)
            w = np.array([e[2] for e in self.edges], dtype=np.float64)
        else:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        order = np.lexsort((j, i))
        i, j, w = i[order], j[order], w[order]
        if i.size > 1 and np.any((i[1:] == i[:-1]) & (j[1:] == j[:-1])):
            raise ValueError("an edge given twice")
        keep = w != 0
        return i[keep], j[keep], w[keep]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Graph):
            return NotImplemented
        if self is other:
            return True
        if self.pinning != other.pinning:
            return False
        mine, theirs = self._edge_set_or_none(), other._edge_set_or_none()
        if mine is None or theirs is None:  # values the reader would refuse: compared as given
            return repr(self) == repr(other)
        return all(np.array_equal(a, b) for a, b in zip(mine, theirs, strict=True))

    def __hash__(self) -> int:
        edge_set = self._edge_set_or_none()
        if edge_set is None:
            return hash(repr(self))
        i, j, w = edge_set
        try:
            return hash((self.pinning, i.tobytes(), j.tobytes(), (w + 0.0).tobytes()))
        except TypeError:  # a pinning the reader would refuse (a list in it)
            return hash(repr(self))

    def _edge_set_or_none(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """:meth:`_edge_set`, or None for edges or an adjacency that are not numbers of
        the right shape (the class holds them; the scenario's reader refuses them)."""
        try:
            return self._edge_set()
        except (TypeError, ValueError, OverflowError, KeyError, IndexError, UnicodeError):
            return None

    # -- constructors -------------------------------------------------------------

    @classmethod
    def from_adjacency(cls, adjacency: Any, pinning: Iterable[float]) -> Graph:
        """From a dense N x N adjacency among followers (array-like) and N pinning gains;
        row = receiver (see *Edge direction* in :class:`Graph`).

        Examples
        --------
        >>> Graph.from_adjacency([[0, 0], [1, 0]], [1, 0]).adjacency
        ((0.0, 0.0), (1.0, 0.0))
        """
        return _checked(cls(pinning=float_column(pinning), adjacency=float_column(adjacency)))

    @classmethod
    def from_edges(cls, edges: Iterable[Sequence[Any]], pinning: Iterable[float]) -> Graph:
        """From edges ``(i, j, a_ij)``: follower i receives from follower j, numbered from 1
        (see *Edge direction* in :class:`Graph`).

        Examples
        --------
        >>> Graph.from_edges([(2, 1, 0.5)], [1, 0]).edges
        ((2, 1, 0.5),)
        """
        if not isinstance(edges, (str, list, tuple, np.ndarray)) and isinstance(edges, Iterable):
            edges = [tuple(e) if isinstance(e, Iterable) else e for e in edges]
        return _checked(cls(pinning=float_column(pinning), edges=edges))

    @classmethod
    def from_arrays(cls, i: Any, j: Any, w: Any, pinning: Any) -> Graph:
        """From edge columns (receivers ``i``, senders ``j``, numbered from 1; weights
        ``w``) kept as numpy arrays (:class:`EdgeColumns`): the form for 10^5..10^6
        followers. Same direction as :meth:`from_edges` (see *Edge direction* in
        :class:`Graph`); a follower number below 1 (0-based indices) is refused here, as
        a :class:`~etsmc.ConfigError` naming ``graph.edges[k]``.

        Examples
        --------
        >>> g = Graph.from_arrays([2], [1], [0.5], pinning=[1, 0])
        >>> g.edges[0], g == Graph.from_edges([(2, 1, 0.5)], [1, 0])
        ((2, 1, 0.5), True)
        """
        b = float_column(pinning)
        shared = isinstance(b, np.ndarray) and b.ndim == 1
        return _checked(cls(pinning=_shared_floats(b) if shared else b, edges=EdgeColumns(i, j, w)))

    @classmethod
    def from_networkx(cls, graph: nx.Graph, *, weight: str = "weight") -> Graph:
        """From a networkx graph on nodes ``0`` (the leader) and ``1..N`` (followers).

        Directed (``nx.DiGraph``): an edge ``(j, i)`` means *i receives from j*
        (information flows along the arrow); its ``weight`` attribute (default 1) is
        ``a_ij``, or the pinning gain ``b_i`` when ``j = 0``. The leader receives from
        nobody. Undirected (``nx.Graph``): an edge ``{i, j}`` is both directions, and
        ``{0, i}`` pins follower ``i``. See *Edge direction* in :class:`Graph`.

        Examples
        --------
        >>> import networkx as nx
        >>> G = nx.DiGraph([(0, 1), (1, 2)])
        >>> g = Graph.from_networkx(G)
        >>> g.pinning, g.edges
        ((1.0, 0.0), ((2, 1, 1.0),))
        >>> Graph.from_networkx(nx.path_graph(3)).edges  # undirected: both ways
        ((1, 2, 1.0), (2, 1, 1.0))
        """
        if not all(hasattr(graph, a) for a in ("nodes", "edges", "is_directed")):
            raise config_error("graph", f"graph: expected a networkx graph, got {type(graph).__name__}")
        if not isinstance(weight, str):
            raise config_error("weight", f"weight: expected the name of an edge attribute, got {weight!r:.60}")
        nodes = list(graph.nodes)
        n = len(nodes) - 1
        if set(nodes) != set(range(n + 1)) or n < 1:
            raise config_error(
                "graph", f"graph: nodes must be 0 (the leader) and 1..N, got {nodes[:10]}"
            )
        pinning = [0.0] * n
        edges = []
        arcs = list(graph.edges(data=True))
        if not graph.is_directed():
            # {i, j}: i hears j and j hears i; {0, i}: pins i (the leader hears nobody).
            both = []
            for a, b, data in arcs:
                for u, v in [(a, b)] if a == b else [(a, b), (b, a)]:
                    if not (v == 0 and u != 0):
                        both.append((u, v, data))
            arcs = both
        for j, i, data in sorted(arcs, key=lambda e: (e[1], e[0])):
            w = data.get(weight, 1.0)
            if i == 0:
                raise config_error("graph", f"graph: the leader (node 0) receives from nobody, got edge ({j}, 0)")
            if j == 0:
                pinning[i - 1] = w
            else:
                edges.append((i, j, w))
        return _checked(cls(pinning=tuple(pinning), edges=tuple(edges)))

    # -- views --------------------------------------------------------------------

    def to_adjacency(self) -> np.ndarray:
        """The dense N x N adjacency among followers (``A[i-1, j-1] = a_ij``), N the number
        of pinning gains; a :class:`~etsmc.ConfigError` for what a scenario's graph
        refuses (a number outside 1..N, a weight below 0, a self-loop, an edge given
        twice), reachability aside."""
        return _etsmc.adjacency(self.to_dict())

    def to_networkx(self) -> nx.DiGraph:
        """A :class:`networkx.DiGraph` on nodes 0..N, as :meth:`from_networkx` reads it."""
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(range(self.n + 1))
        for i, b in enumerate(self.pinning, start=1):
            if b != 0:
                g.add_edge(0, i, weight=b)
        a = self.to_adjacency()
        for i, j in zip(*np.nonzero(a), strict=True):
            g.add_edge(int(j) + 1, int(i) + 1, weight=float(a[i, j]))
        return g

    def to_dict(self) -> dict[str, Any]:
        """The ``[graph]`` table (:class:`EdgeColumns` as its three columns)."""
        out: dict[str, Any] = {}
        if self.adjacency is not None:
            out["adjacency"] = [list(r) for r in self.adjacency] if _rows(self.adjacency) else self.adjacency
        if isinstance(self.edges, EdgeColumns):
            out["edges"] = {"i": self.edges.i, "j": self.edges.j, "w": self.edges.w}
            out["pinning"] = float_column(self.pinning)
            return out
        if self.edges is not None:
            out["edges"] = [list(e) for e in self.edges] if _rows(self.edges) else self.edges
        out["pinning"] = list(self.pinning) if isinstance(self.pinning, tuple) else self.pinning
        return out

    @classmethod
    def _canonical(cls, c: Mapping[str, Any]) -> Graph:
        """From the reader's canonical ``[graph]`` (edge columns as numpy arrays)."""
        edges = c.get("edges")
        if isinstance(edges, Mapping):
            return cls(pinning=_shared_floats(c["pinning"]), edges=EdgeColumns(edges["i"], edges["j"], edges["w"]))
        pinning = c["pinning"]
        return cls(
            pinning=_shared_floats(pinning) if hasattr(pinning, "tolist") else tuple(pinning),
            adjacency=None if c.get("adjacency") is None else tuple(map(tuple, c["adjacency"])),
            edges=None if edges is None else tuple(map(tuple, edges)),
        )


def _rows(value: Any) -> bool:
    return isinstance(value, tuple) and all(isinstance(r, tuple) for r in value)


@dataclasses.dataclass(frozen=True)
class GraphReport:
    """The graph checks (README, Semantics), from :meth:`etsmc.Scenario.check`.

    Attributes
    ----------
    reachable : bool
        Every follower is reachable from the leader (so ``H = L + B`` is nonsingular).
    unreachable : tuple of int
        The followers (1..N) that are not.
    eig_l : tuple of complex
        Eigenvalues of the Laplacian ``L``, sorted by real part (empty for very large N).
    lambda2 : float or None
        Second smallest real part of ``eig(L)``; None for N = 1 or when ``eig(L)`` is
        not computed (a graph with cycles above 300 followers; a warning says why). On a
        directed graph ``L`` is not symmetric and that eigenvalue may be one of a complex
        pair: ``lambda2`` is then its real part (``str`` of the report says so).
    warnings : tuple of str
        E.g. the trigger's ``beta`` outside ``(0, lambda_2)``.
    """

    reachable: bool
    unreachable: tuple[int, ...]
    eig_l: tuple[complex, ...]
    lambda2: float | None
    warnings: tuple[str, ...]

    @classmethod
    def _from_raw(cls, raw: Mapping[str, Any]) -> GraphReport:
        return cls(
            reachable=bool(raw["reachable"]),
            unreachable=tuple(int(i) for i in raw["unreachable"]),
            eig_l=tuple(complex(re, im) for re, im in raw["eig_l"]),
            lambda2=None if raw["lambda2"] is None else float(raw["lambda2"]),
            warnings=tuple(raw["warnings"]),
        )

    def _lambda2_line(self, fmt: Any) -> str:
        lam = self.lambda2
        if lam is None or lam != lam:  # None (not computed) or NaN
            return "lambda_2:    not computed"
        # The eigenvalue lambda_2 is the real part of (eig_l is sorted by real part).
        z = self.eig_l[1] if len(self.eig_l) >= 2 else None
        if z is not None and z.imag != 0:
            return f"lambda_2 (real part): {lam:.6g}, of the complex pair {fmt(z)}, {fmt(z.conjugate())}"
        return f"lambda_2:    {lam:.6g}"

    def __str__(self) -> str:
        def fmt(z: complex) -> str:
            return f"{z.real:.6g}" if z.imag == 0 else f"{z.real:.6g}{z.imag:+.6g}j"

        lines = [
            "reachable:   " + ("yes, every follower" if self.reachable else "no"),
            "unreachable: " + (", ".join(map(str, self.unreachable)) or "none"),
            "eig(L):      " + ("{" + ", ".join(fmt(z) for z in self.eig_l) + "}" if self.eig_l else "not computed"),
            self._lambda2_line(fmt),
        ]
        lines += [f"warning:     {w}" for w in self.warnings]
        return "\n".join(lines)
