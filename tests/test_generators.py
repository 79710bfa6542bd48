"""Seeded swarm generators: reachable graphs, cyclic dynamics, determinism."""

from __future__ import annotations

import collections
import doctest
import importlib

import numpy as np
import pytest

import etsmc
from etsmc import presets
from etsmc.generators import random_reachable_graph, swarm


def reached_from_leader(graph: etsmc.Graph) -> set[int]:
    """Breadth-first search along the information flow (j -> i for an edge (i, j)),
    from the pinned followers: an independent check of the Rust reachability."""
    listeners = collections.defaultdict(list)
    for i, j, _ in graph.edges:
        listeners[j].append(i)
    seen = {k for k, b in enumerate(graph.pinning, start=1) if b > 0}
    queue = collections.deque(seen)
    while queue:
        j = queue.popleft()
        for i in listeners[j]:
            if i not in seen:
                seen.add(i)
                queue.append(i)
    return seen


@pytest.mark.parametrize(("n", "extra", "pinned"), [(1, 0, 1), (2, 0, 1), (7, 3, 2), (1000, None, None), (20000, 0, 1)])
def test_every_follower_is_reachable(n, extra, pinned) -> None:
    g = random_reachable_graph(n, extra_edges=extra, pinned=pinned, seed=n)
    assert g.n == n
    assert reached_from_leader(g) == set(range(1, n + 1))
    p = max(1, n // 100) if pinned is None else pinned
    e = n if extra is None else extra
    assert sum(b > 0 for b in g.pinning) == p
    assert len(g.edges) == n - p + e  # the tree and exactly the extra edges asked for
    pairs = [(i, j) for i, j, _ in g.edges]
    assert len(set(pairs)) == len(pairs)
    assert all(i != j and 1 <= i <= n and 1 <= j <= n for i, j in pairs)
    assert pairs == sorted(pairs)


# Sizes 50..2000 are left out: there Scenario.check() computes eig(L) with nalgebra,
# whose Schur iteration does not terminate on these Laplacians (nalgebra issues 611,
# 764, 1528); above 300 followers (EIGEN_LIMIT) eig(L) of a graph with cycles is skipped.
@pytest.mark.parametrize("n", [3, 30, 2500])
def test_swarm_passes_the_graph_check(n) -> None:
    report = swarm(n, seed=1).check()
    assert report.reachable
    assert report.unreachable == ()


def test_a_complete_graph_can_be_asked_for() -> None:
    n = 5
    g = random_reachable_graph(n, extra_edges=n * (n - 1) - (n - 1), pinned=1)
    assert len(g.edges) == n * (n - 1)
    with pytest.raises(etsmc.ConfigError, match="extra_edges"):
        random_reachable_graph(n, extra_edges=n * (n - 1) - (n - 1) + 1, pinned=1)


def test_seeded_determinism() -> None:
    a = swarm(300, seed=7, weights=(0.5, 2.0))
    assert a == swarm(300, seed=7, weights=(0.5, 2.0))
    b = swarm(300, seed=8, weights=(0.5, 2.0))
    assert a.graph != b.graph
    assert [f.x0 for f in a.followers] != [f.x0 for f in b.followers]


def test_weights() -> None:
    g = random_reachable_graph(400, extra_edges=400, pinned=10, weights=(0.5, 2.0), seed=3)
    w = np.array([e[2] for e in g.edges] + [b for b in g.pinning if b > 0])
    assert w.size == len(g.edges) + 10
    assert np.all((w >= 0.5) & (w < 2.0))
    assert np.unique(w).size == w.size  # drawn, not constant
    unit = random_reachable_graph(400, seed=3)
    assert {e[2] for e in unit.edges} == {1.0}
    assert {b for b in unit.pinning} == {0.0, 1.0}


def test_cyclic_dynamics_and_the_papers_leader() -> None:
    paper = presets.sinha2017()
    s = swarm(10, seed=0, x0_range=(-1.0, 1.0), t_end=0.5)
    assert [f.dynamics for f in s.followers] == [paper.followers[k % 4].dynamics for k in range(10)]
    assert s.leader == paper.leader
    assert s.definitions == paper.definitions
    assert all(-1.0 <= f.x0[0] < 1.0 for f in s.followers)
    assert s.controller.law == "local"
    assert (s.trigger.rule, s.trigger.signal, s.trigger.mode) == ("sinha2017", "sigma", "gap")
    assert dict(s.trigger.params) == dict(paper.trigger.params)
    assert (s.t_end, s.dt, s.record) == (0.5, 1e-3, "summary")


def test_a_swarm_runs() -> None:
    s = swarm(2000, seed=2, t_end=0.02)
    summary = etsmc.simulate(s).summary()
    assert summary.height == 2000
    assert summary["final_error"].is_finite().all()
    assert summary["events"].min() >= 1


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"n": 0}, "n"), ({"n": 5, "pinned": 6}, "pinned"), ({"n": 5, "pinned": 0}, "pinned"),
     ({"n": 5, "extra_edges": -1}, "extra_edges"), ({"n": 5, "weights": "gauss"}, "weights"),
     ({"n": 5, "weights": (0.0, 1.0)}, "weights"), ({"n": 2.5}, "n")],
)  # fmt: skip
def test_bad_arguments(kw, field) -> None:
    with pytest.raises(etsmc.ConfigError, match=field) as err:
        random_reachable_graph(**kw)
    assert err.value.field == field


def test_docstring_examples() -> None:
    failed, attempted = doctest.testmod(importlib.import_module("etsmc.generators"))
    assert attempted > 0
    assert failed == 0
