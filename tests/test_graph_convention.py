"""One edge-direction convention for every Graph constructor; equality by topology;
0-based edge columns refused when built; lambda_2 of a complex pair labelled."""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
import pytest

import etsmc
from etsmc import ConfigError, Graph, GraphReport, Trigger, presets

# The paper's graph, written out by hand: 1 hears 3, 3 hears 2, 4 hears 3; 1 and 2 pinned.
PAPER_EDGES = [(1, 3, 1.0), (3, 2, 1.0), (4, 3, 1.0)]
PAPER_PINNING = [1.0, 1.0, 0.0, 0.0]


def test_an_undirected_networkx_graph_is_both_directions() -> None:
    g = Graph.from_networkx(nx.path_graph(4))  # 0 - 1 - 2 - 3
    # {0, 1} pins follower 1; {1, 2} and {2, 3} are heard both ways.
    assert g.pinning == (1.0, 0.0, 0.0)
    assert g.edges == ((1, 2, 1.0), (2, 1, 1.0), (2, 3, 1.0), (3, 2, 1.0))
    a = g.to_adjacency()
    np.testing.assert_array_equal(a, [[0, 1, 0], [1, 0, 1], [0, 1, 0]])
    assert (a == a.T).all()
    # Not the one-way chain it used to be.
    assert g != Graph.from_networkx(nx.DiGraph([(0, 1), (1, 2), (2, 3)]))


def test_undirected_weights_and_the_leader() -> None:
    G = nx.Graph()
    G.add_weighted_edges_from([(2, 0, 3.0), (1, 2, 0.5), (2, 3, 2.0)])
    g = Graph.from_networkx(G)
    assert g.pinning == (0.0, 3.0, 0.0)  # an edge to node 0 pins; its order does not matter
    np.testing.assert_array_equal(g.to_adjacency(), [[0, 0.5, 0], [0.5, 0, 2.0], [0, 2.0, 0]])
    # The leader hears nobody: its row of the directed round trip is empty.
    assert list(g.to_networkx().predecessors(0)) == []
    report = presets.sinha2017(dt=1e-3, t_end=0.1).with_overrides(
        graph=Graph.from_networkx(nx.Graph([(0, 1), (1, 2), (2, 3), (3, 4)]))
    ).check()
    assert report.reachable
    # Directed: an edge into the leader is still refused.
    with pytest.raises(ConfigError, match="receives from nobody"):
        Graph.from_networkx(nx.DiGraph([(0, 1), (1, 0)]))


def test_the_same_topology_is_equal_whatever_built_it() -> None:
    i, j, w = (np.array(c) for c in zip(*PAPER_EDGES, strict=True))
    adj = np.zeros((4, 4))
    for a, b, x in PAPER_EDGES:
        adj[a - 1, b - 1] = x
    G = nx.DiGraph()
    G.add_nodes_from(range(5))
    G.add_edges_from([(0, 1), (0, 2)] + [(b, a) for a, b, _ in PAPER_EDGES])  # sender -> receiver
    graphs = [
        Graph.from_adjacency(adj, PAPER_PINNING),
        Graph.from_edges(PAPER_EDGES, PAPER_PINNING),
        Graph.from_edges(list(reversed(PAPER_EDGES)), [1, 1, 0, 0]),  # order, int gains
        Graph.from_arrays(i, j, w, np.array(PAPER_PINNING)),
        Graph.from_networkx(G),
        Graph.from_edges([*PAPER_EDGES, (2, 4, 0.0)], PAPER_PINNING),  # a zero weight is no edge
        presets.sinha2017().graph,
    ]
    for g in graphs:
        assert g == graphs[0], g
        assert hash(g) == hash(graphs[0]), g
    assert len(set(graphs)) == 1
    # ... and a different one is not.
    assert Graph.from_edges([(1, 3, 2.0), (3, 2, 1.0), (4, 3, 1.0)], PAPER_PINNING) != graphs[0]
    assert Graph.from_edges(PAPER_EDGES, [1.0, 0.0, 1.0, 0.0]) != graphs[0]
    assert Graph.from_edges([(3, 1, 1.0), (3, 2, 1.0), (4, 3, 1.0)], PAPER_PINNING) != graphs[0]  # reversed
    assert graphs[0] != "graph"
    # An edge given twice (which the reader refuses) is not its summed weight.
    assert Graph.from_edges([(1, 3, 0.25), (3, 2, 1.0), (4, 3, 1.0), (1, 3, 0.75)], PAPER_PINNING) != graphs[0]
    # Scenarios built on equal graphs are equal.
    paper = presets.sinha2017(dt=1e-3, t_end=0.1)
    assert paper.with_overrides(graph=graphs[3]) == paper


@pytest.mark.parametrize(
    ("i", "j", "field", "who"),
    [([0, 1, 2], [1, 2, 3], "graph.edges[0]", "i = 0"), ([2, 3, 4], [1, 2, 0], "graph.edges[2]", "j = 0")],
)
def test_from_arrays_refuses_zero_based_indices_when_built(i, j, field, who) -> None:
    with pytest.raises(ConfigError) as err:
        Graph.from_arrays(np.array(i), np.array(j), np.ones(3), pinning=np.eye(1, 4)[0])
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}: follower numbers are 1..N") and who in str(err.value)


def test_lambda2_of_a_complex_pair_is_labelled_as_its_real_part() -> None:
    # A directed 3-cycle 1 <- 3 <- 2 <- 1, follower 1 pinned: eig(L) = 1 - exp(2 pi i k / 3)
    # = 0, 1.5 -+ 0.866j, so lambda_2 = 1.5 is the real part of a complex pair.
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    cyc = dataclasses.replace(
        base,
        followers=base.followers[:3],
        graph=Graph.from_edges([(1, 3, 1.0), (3, 2, 1.0), (2, 1, 1.0)], [1, 0, 0]),
        trigger=Trigger.periodic(0.01),
    )
    report = cyc.check()
    assert report.lambda2 == pytest.approx(1.5)
    assert report.eig_l[1] == pytest.approx(complex(1.5, -np.sqrt(3) / 2))
    text = str(report)
    assert "lambda_2 (real part): 1.5," in text and "1.5-0.866025j" in text
    # A real lambda_2 reads as before; one that was not computed (None or NaN) says so.
    assert "lambda_2:    1\n" in str(base.check()) + "\n"
    for missing in (None, float("nan")):
        r = GraphReport(reachable=True, unreachable=(), eig_l=(), lambda2=missing, warnings=())  # type: ignore
        assert "lambda_2:    not computed" in str(r)


def test_a_graph_with_an_edge_given_twice_equals_only_its_like() -> None:
    """The reader refuses an edge given twice; such a graph is not equal to the graph of
    the summed weight (which the reader takes), only to one given the same way."""
    twice = Graph.from_edges([(2, 1, 0.5), (2, 1, 0.5)], [1, 0])
    summed = Graph.from_edges([(2, 1, 1.0)], [1, 0])
    assert twice != summed
    assert twice == Graph.from_edges([(2, 1, 0.5), (2, 1, 0.5)], [1, 0])
    assert hash(twice) == hash(Graph.from_edges([(2, 1, 0.5), (2, 1, 0.5)], [1, 0]))
    as_columns = Graph.from_arrays([2, 2], [1, 1], [0.5, 0.5], [1, 0])
    assert as_columns != summed
    scenario = presets.sinha2017()
    with pytest.raises(etsmc.ConfigError, match="given twice"):
        etsmc.simulate(dataclasses.replace(scenario, graph=Graph.from_edges([(2, 1, 0.5), (2, 1, 0.5), (3, 2, 1.0), (4, 3, 1.0)], [1, 0, 0, 0])))
