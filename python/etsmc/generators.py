"""Seeded generators of large swarms: reachable random graphs and ready scenarios.

:func:`random_reachable_graph` draws a random directed graph on followers 1..N in
which every follower is reachable from the leader (so ``H = L + B`` is
nonsingular, as :meth:`etsmc.Scenario.check` requires); :func:`swarm` puts the paper's
leader and its four follower dynamics (assigned cyclically) on such a graph, so that a scenario of
10^6 agents is one call. Both are deterministic functions of ``seed`` and cost
O(N + edges) with numpy; the graph is an edge list, never a dense matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from etsmc import _memory, presets
from etsmc.errors import config_error
from etsmc.graph import Graph
from etsmc.scenario import Controller, Scenario, Trigger
from etsmc.table import FollowerKind, FollowerTable

__all__ = ["random_reachable_graph", "swarm"]


def _count(value: int, name: str, low: int, high: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise config_error(name, f"{name}: expected an integer in [{low}, {high}], got {value!r:.60}")
    return int(value)


_BYTES_PER_ITEM = 80
"""A generous bound on the bytes :func:`random_reachable_graph` takes per follower and
per edge while it draws (int64 keys, their sorted copies, the columns)."""


def _fits(n: int, edges: int) -> None:
    """Refuses a graph whose drawing would not fit in the memory available now (rather
    than a MemoryError, or the process killed, half-way)."""
    need = _BYTES_PER_ITEM * (n + edges)
    available = _memory.available_bytes()
    if available is not None and need > available:
        name = "extra_edges" if edges > n else "n"
        raise config_error(
            name,
            f"{name}: a graph of {n} followers and {n + edges} edges needs about {need / 2**30:.3g} GiB, "
            f"more than the {available / 2**30:.3g} GiB available",
        )


def _seed(value: Any) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise config_error("seed", f"seed: expected an integer >= 0, got {value!r:.60}")
    return int(value)


def _pair(value: Any, name: str) -> tuple[float, float]:
    """Two finite real numbers ``(low, high)``, ``low <= high``."""
    try:
        if isinstance(value, (str, bytes)) or len(value) != 2:
            raise TypeError
        real = (int, float, np.integer, np.floating)
        if any(isinstance(v, (bool, np.bool_)) or not isinstance(v, real) for v in value):
            raise TypeError
        low, high = (float(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise config_error(name, f"{name}: expected two numbers (low, high), got {value!r:.60}") from None
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise config_error(name, f"{name}: need finite low <= high, got ({low}, {high})")
    return low, high


def _weights(rng: np.random.Generator, weights: str | Sequence[float], size: int) -> np.ndarray:
    if isinstance(weights, str):
        if weights != "unit":
            raise config_error("weights", f"weights: expected 'unit' or (low, high), got {weights!r:.60}")
        return np.ones(size)
    low, high = _pair(weights, "weights")
    if not 0 < low:
        raise config_error("weights", f"weights: need 0 < low <= high < inf, got ({low}, {high})")
    return rng.uniform(low, high, size)


def _sorted_unique(keys: np.ndarray) -> np.ndarray:
    # np.sort and a mask: several times faster than np.unique on 10^6 int64 keys.
    keys = np.sort(keys)
    return keys[np.concatenate([keys[:1] == keys[:1], keys[1:] != keys[:-1]])]


def _edge_arrays(
    n: int, extra_edges: int, pinned: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(receiver i, sender j) 1-based, sorted by (i, j), without duplicates; and the
    pinned followers."""
    order = rng.permutation(n) + 1  # followers in the order they join the tree
    roots = order[:pinned]
    # Follower order[k] (k >= pinned) receives from a uniformly drawn earlier one: a
    # random recursive tree (depth O(log N)) hanging from the pinned followers.
    k = np.arange(pinned, n)
    tree_i = order[pinned:]
    tree_j = order[rng.integers(0, k)] if n > pinned else order[:0]
    keys = _sorted_unique(tree_i.astype(np.int64) * (n + 1) + tree_j)
    target = keys.size + extra_edges
    while keys.size < target:
        want = target - keys.size
        i = rng.integers(1, n + 1, size=want)
        j = rng.integers(1, n, size=want)
        j += j >= i  # uniform over j != i
        keys = _sorted_unique(np.concatenate([keys, i * (n + 1) + j]))
    return keys // (n + 1), keys % (n + 1), roots


def random_reachable_graph(
    n: int,
    *,
    extra_edges: int | None = None,
    pinned: int | None = None,
    weights: str | Sequence[float] = "unit",
    seed: int = 0,
) -> Graph:
    """A random digraph on followers 1..N in which every follower hears the leader.

    ``pinned`` followers, drawn at random, are pinned to the leader; every other
    follower, in a random order, receives from one follower drawn uniformly among
    those before it (a random recursive tree rooted at the leader, depth O(log N)).
    Then ``extra_edges`` distinct random edges ``i <- j`` (``i != j``, not already
    present) are added. Every follower is therefore reachable from the leader.

    Parameters
    ----------
    n : int
        Number of followers N >= 1. A graph that would not fit in the memory
        available now (about 80 bytes per follower and per edge while drawing) is a
        :class:`~etsmc.ConfigError` naming ``n`` (or ``extra_edges``).
    extra_edges : int, optional
        Edges beyond the tree [N, i.e. a mean in-degree of about 2]; at most
        ``N (N - 1) - (N - pinned)``.
    pinned : int, optional
        Followers pinned to the leader, in 1..N [max(1, N // 100)].
    weights : "unit" or (low, high)
        Every ``a_ij`` and ``b_i`` is 1, or drawn uniformly in ``[low, high)``, ``low > 0``.
    seed : int
        Seed of :func:`numpy.random.default_rng`, an integer >= 0; the graph is a function of
        ``(n, extra_edges, pinned, weights, seed)``.

    Returns
    -------
    Graph
        With ``edges`` sorted by ``(i, j)`` and ``N - pinned + extra_edges`` of them, as
        :class:`~etsmc.graph.EdgeColumns` (numpy columns, 16 bytes per edge).

    Examples
    --------
    >>> g = random_reachable_graph(1000, extra_edges=500, pinned=3, seed=1)
    >>> len(g.edges), sum(b > 0 for b in g.pinning)
    (1497, 3)
    >>> g == random_reachable_graph(1000, extra_edges=500, pinned=3, seed=1)
    True
    """
    n = _count(n, "n", 1, 2**40)
    pinned = _count(max(1, n // 100) if pinned is None else pinned, "pinned", 1, n)
    extra_edges = _count(n if extra_edges is None else extra_edges, "extra_edges", 0, n * (n - 1) - (n - pinned))
    _fits(n, extra_edges)
    rng = np.random.default_rng(_seed(seed))
    i, j, roots = _edge_arrays(n, extra_edges, pinned, rng)
    w = _weights(rng, weights, i.size + pinned)
    pinning = np.zeros(n)
    pinning[roots - 1] = w[i.size :]
    return Graph.from_arrays(i, j, w[: i.size], pinning)


def swarm(
    n: int,
    *,
    law: str = "local",
    trigger: Trigger | None = None,
    dt: float = 1e-3,
    t_end: float = 1.0,
    seed: int = 0,
    extra_edges: int | None = None,
    pinned: int | None = None,
    weights: str | Sequence[float] = "unit",
    x0_range: tuple[float, float] = (-10.0, 10.0),
    disturbance: str = "0",
    record: str = "summary",
) -> Scenario:
    """A swarm of N followers: the paper's leader and dynamics on a random graph.

    Follower i gets the paper's dynamics ``f_((i - 1) mod 4 + 1)`` (the paper's section V),
    an initial state drawn uniformly in ``x0_range``, and the graph of
    :func:`random_reachable_graph`. The followers are a :class:`~etsmc.FollowerTable`
    (four kinds and numpy columns) and the edges numpy columns, so the scenario is
    O(N + edges) numbers, not one object per follower or edge. The leader
    (``x0 = 0``), ``K = 15`` and ``tau = 0.5`` are the paper's. m = 1.

    Parameters
    ----------
    n : int
        Number of followers.
    law : str
        ``local`` (distributed, O(N + edges) per step), ``cancel`` or ``paper``.
    trigger : Trigger, optional
        [eq. (27) with the paper's numbers on the gap of the local sliding variable:
        ``Trigger.sinha2017(g1=0.8, g2=0.8, c0=1e-4, c1=0.2499, beta=1,
        signal="sigma", mode="gap")``; an unpinned follower cannot know its tracking
        error under ``local``].
    dt, t_end : float
        Step and final time.
    seed : int
        Seeds the graph and the initial states (an integer >= 0).
    extra_edges, pinned, weights
        As for :func:`random_reachable_graph`.
    x0_range : (float, float)
        Initial states are uniform in ``[low, high)`` (finite, ``low <= high``).
    disturbance : str
        ``d_i(t)`` of every follower ["0"].
    record : str
        ``summary`` [the default here: O(N) memory], ``events`` or ``full``.

    Returns
    -------
    Scenario

    Examples
    --------
    >>> s = swarm(8, seed=3)
    >>> s.n, s.controller.law, s.trigger.signal, s.record
    (8, 'local', 'sigma', 'summary')
    >>> s.followers[4].dynamics == s.followers[0].dynamics
    True
    """
    seed = _seed(seed)
    low, high = _pair(x0_range, "x0_range")
    paper = presets.sinha2017(dt=1e-3, t_end=1.0)  # its parts (dt and t_end are set below)
    graph = random_reachable_graph(n, extra_edges=extra_edges, pinned=pinned, weights=weights, seed=seed)
    if trigger is None:
        trigger = Trigger(rule=paper.trigger.rule, params=paper.trigger.params, signal="sigma", mode="gap")
    # The graph used the generator's first draws; the states come from a second stream.
    x0 = np.random.default_rng([seed, 1]).uniform(low, high, graph.n)
    kinds = [FollowerKind(dynamics=f.dynamics, disturbance=disturbance) for f in paper.followers]
    followers = FollowerTable(kinds=kinds, kind=np.arange(graph.n) % len(kinds), x0=x0)
    return Scenario(
        definitions=paper.definitions,
        leader=paper.leader,
        followers=followers,
        graph=graph,
        controller=Controller(law=law, K=paper.controller.K, tau=paper.controller.tau),
        trigger=trigger,
        t_end=t_end,
        dt=dt,
        record=record,
    )
