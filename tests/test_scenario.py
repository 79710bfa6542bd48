"""Scenarios: keyword API, dict and TOML schema, round trips, graphs, checks."""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib

import networkx as nx
import numpy as np
import polars as pl
import pytest

import etsmc
from etsmc import (
    ConfigError,
    Controller,
    ExpressionError,
    Follower,
    Graph,
    GraphError,
    Leader,
    Scenario,
    Trigger,
    presets,
)

# The paper's example written out by hand from the paper's section V (with the changes of
# README, "Where we deviate from the paper, and why") in the format of docs/scenario.md: an
# independent statement of what presets.sinha2017("matched") must be.
PAPER_TOML = """
[simulation]
t_end = 2.0
dt = 1e-3

[definitions]
u0 = "2*cos(0.1*pi*t)/(1 + exp(-t))"

[graph]
adjacency = [[0,0,1,0],[0,0,0,0],[0,1,0,0],[0,0,1,0]]
pinning = [1, 1, 0, 0]

[leader]
dynamics = "u0*cos(t) + 0.2*sin(x)"
x0 = 0.0

[[followers]]
dynamics = "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)"
x0 = 10.0
disturbance = "0.3*sin(pi^2*t^2)"

[[followers]]
dynamics = "0.1*sin(x) + cos(2*pi*t)"
x0 = -7
disturbance = "0.3*sin(pi^2*t^2)"

[[followers]]
dynamics = "-x*cos(t) - sin(x) - cos(x)"
x0 = 4.0
disturbance = "0.3*sin(pi^2*t^2)"

[[followers]]
dynamics = "sin(x) + cos(exp(-x*t))"
x0 = -9.0
offset = 0.0
disturbance = "0.3*sin(pi^2*t^2)"

[controller]
law = "paper"
K = 15
tau = 0.5

[trigger]
rule = "sinha2017"
signal = "tracking"
mode = "level"
g1 = 0.8
g2 = 0.8
c0 = 1e-4
c1 = 0.2499
beta = 1.0
min_interval = 0.0
max_interval = inf
"""


def frames(result: etsmc.Result) -> list[pl.DataFrame | None]:
    return [result.trajectory, result.events, result.summary()]


def assert_same_run(a: Scenario, b: Scenario) -> None:
    for fa, fb in zip(frames(etsmc.simulate(a)), frames(etsmc.simulate(b)), strict=True):
        assert (fa is None) == (fb is None)
        if fa is not None:
            assert fa.equals(fb, null_equal=True)


def two_dimensional() -> Scenario:
    """m = 2, an edge list, per-follower triggers (one replacing, one overriding)."""
    return Scenario(
        definitions={"w": "2*pi*0.1"},
        leader=Leader(dynamics=["-w*x[1]", "w*x[0]"], x0=[1.0, 0.0]),
        followers=[
            Follower(dynamics=["0", "0"], x0=[3.0, -1.0], offset=[0.5, 0.0]),
            Follower(dynamics=["-x[0]", "sin(x[1])"], x0=[-2.0, 2.0], disturbance=["0.1*sin(t)", "0"],
                     trigger=Trigger.periodic(0.01, signal="sigma")),
            Follower(dynamics=["x[1]", "-x[0]"], x0=[0.0, 4.0],
                     trigger=Trigger.static(0.05, signal="sigma", max_interval=0.1)),
        ],
        graph=Graph.from_edges([(2, 1, 1.0), (3, 2, 0.5)], pinning=[1, 0, 0.5]),
        controller=Controller(law="local", K=4.0, tau=0.6),
        trigger=Trigger.relative(0.2, 1e-3, signal="sigma", min_interval=2e-3),
        t_end=1.0,
        dt=1e-3,
        record_every=3,
        settle_tol=0.05,
    )


# -- round trips ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "scenario",
    [presets.sinha2017("formation_matched", dt=1e-3, t_end=1.0), two_dimensional()],
    ids=["paper", "m2"],
)
def test_toml_round_trip_simulates_identically(scenario: Scenario, tmp_path) -> None:
    path = tmp_path / "s.toml"
    scenario.to_toml(path)
    back = Scenario.from_toml(path)
    assert back == scenario
    assert etsmc._etsmc.Spec.read(*back._source)[1] == etsmc._etsmc.Spec.read(*scenario._source)[1]
    assert_same_run(scenario, back)


def test_toml_text_is_valid_and_keeps_floats_exact() -> None:
    s = two_dimensional().with_overrides({"controller.K": 0.1 + 0.2, "trigger.c0": 1e-17})
    data = tomllib.loads(s.to_toml())
    assert data["controller"]["K"] == 0.1 + 0.2
    assert data["trigger"]["c0"] == 1e-17
    assert data["followers"][2]["trigger"]["max_interval"] == 0.1
    assert math.isinf(data["trigger"]["max_interval"])
    assert Scenario.from_dict(data) == s


def test_toml_writer_escapes_strings() -> None:
    from etsmc import _toml

    doc = {"a": {'we"ird key': 'quote " back\\slash\ttab\nnewline\x01'}, "b": [[1, 2.5], [-math.inf]]}
    assert tomllib.loads(_toml.dumps(doc)) == doc


def test_dict_toml_and_preset_agree(tmp_path) -> None:
    path = tmp_path / "paper.toml"
    path.write_text(PAPER_TOML)
    from_file = Scenario.from_toml(path)
    from_dict = Scenario.from_dict(tomllib.loads(PAPER_TOML))
    preset = presets.sinha2017("matched", dt=1e-3, t_end=2.0)
    assert from_file == from_dict == preset
    assert etsmc._etsmc.Spec.read(*from_file._source)[1] == etsmc._etsmc.Spec.read(*preset._source)[1]


def test_the_canonical_form_has_every_default_filled_in() -> None:
    """What the reader makes of a file: every default written out, vectors of m."""
    c = Scenario.from_dict(tomllib.loads(PAPER_TOML.replace("min_interval = 0.0\nmax_interval = inf\n", "")))
    desc = etsmc._etsmc.Spec.read(*c._source)[1]
    assert set(desc) == {"simulation", "definitions", "leader", "followers", "graph", "controller", "trigger"}
    assert desc["simulation"] == {"t_end": 2.0, "dt": 1e-3, "record_every": 1, "record": "full", "settle_tol": 1e-2}
    assert desc["definitions"] == {"u0": "2*cos(0.1*pi*t)/(1 + exp(-t))"}
    assert desc["leader"] == {"dynamics": ["u0*cos(t) + 0.2*sin(x)"], "x0": [0.0], "disturbance": ["0"]}
    assert desc["followers"][0]["offset"] == [0.0] and desc["followers"][0]["trigger"] is None
    assert "edges" not in desc["graph"] and desc["graph"]["pinning"] == [1.0, 1.0, 0.0, 0.0]
    assert desc["trigger"] == {
        "rule": "sinha2017",
        "params": {"g1": 0.8, "g2": 0.8, "c0": 1e-4, "c1": 0.2499, "beta": 1.0},
        "signal": "tracking",
        "mode": "level",
        "min_interval": 0.0,
        "max_interval": math.inf,
        "own": None,
    }
    assert c.m == 1 and c.n == 4 and c.steps == 2000


def test_follower_trigger_overrides_or_replaces() -> None:
    data = tomllib.loads(PAPER_TOML)
    data["followers"][0]["trigger"] = {"c0": 0.01, "max_interval": 0.5}
    data["followers"][1]["trigger"] = {"rule": "periodic", "h": 0.01}
    s = Scenario.from_dict(data)
    first, second = s.followers[0].trigger, s.followers[1].trigger
    # The first sets two keys and follows the scenario's trigger for the others.
    assert first == Trigger.sinha2017(
        g1=0.8, g2=0.8, c0=0.01, c1=0.2499, beta=1.0, mode="level", max_interval=0.5, own=("c0", "max_interval")
    )
    assert first.to_dict() == {"c0": 0.01, "max_interval": 0.5}
    assert second == Trigger.periodic(0.01)
    assert s.followers[2].trigger is None
    events = etsmc.simulate(s, record="events").events
    iet = events.filter(pl.col("agent") == 2)["iet"].drop_nulls().to_numpy()
    np.testing.assert_allclose(iet, 0.01, rtol=1e-9)
    assert events.filter(pl.col("agent") == 1)["iet"].max() <= 0.5 + 1e-9


def test_with_overrides() -> None:
    base = presets.sinha2017(dt=1e-3)
    s = base.with_overrides(dt=5e-4, controller__K=10.0, trigger__c0=1e-3, record="summary")
    assert (s.dt, s.controller.K, s.trigger.params["c0"], s.record) == (5e-4, 10.0, 1e-3, "summary")
    assert s.with_overrides({"followers[3].x0": 1.5}).followers[2].x0 == (1.5,)
    assert base.with_overrides(trigger=Trigger.periodic(0.1)).trigger.rule == "periodic"
    with pytest.raises(ConfigError) as err:
        base.with_overrides(controller__K="ten")
    assert err.value.field == "controller.K"
    with pytest.raises(ConfigError):
        base.with_overrides({"followers[9].x0": 1.0})


# -- schema errors --------------------------------------------------------------------


def paper_dict() -> dict:
    return tomllib.loads(PAPER_TOML)


@pytest.mark.parametrize(
    ("path", "field", "label"),
    [
        ((), "bogus", "the scenario"),
        (("simulation",), "simulation.dtt", "[simulation]"),
        (("graph",), "graph.adjacencyy", "[graph]"),
        (("leader",), "leader.offset", "[leader]"),
        (("followers", 1), "followers[2].dynamic", "[[followers]] (follower 2)"),
        (("controller",), "controller.k", "[controller]"),
    ],
)
def test_unknown_key_names_key_and_table(path, field, label) -> None:
    data = paper_dict()
    node = data
    for p in path:
        node = node[p]
    key = field.rsplit(".", 1)[-1]
    node[key] = 1.0
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}: unknown key {key!r} in {label}")


@pytest.mark.parametrize(
    ("path", "value", "field", "expected"),
    [
        (("simulation", "dt"), "1e-3", "simulation.dt", "expected a number, got str"),
        (("simulation", "t_end"), True, "simulation.t_end", "expected a number, got bool"),
        (("simulation", "record_every"), 2.0, "simulation.record_every", "expected an integer"),
        (("simulation", "record"), 1, "simulation.record", "expected a string"),
        (("definitions", "u0"), 2.0, "definitions.u0", "expected a string"),
        (("graph", "pinning"), "1 1 0 0", "graph.pinning", "expected a list of numbers"),
        (("graph", "adjacency"), [[0, 0, 1, 0], [0, 0, 0, 0], [0, "1", 0, 0], [0, 0, 1, 0]],
         "graph.adjacency[2][1]", "expected a number"),
        (("leader", "x0"), "0", "leader.x0", "expected a list of numbers"),
        (("leader", "dynamics"), 0.0, "leader.dynamics", "expected an expression"),
        (("followers", 2, "offset"), False, "followers[3].offset", "expected a list of numbers"),
        (("followers", 3, "disturbance"), [1], "followers[4].disturbance[0]", "expected a string"),
        (("controller", "K"), True, "controller.K", "expected a number, got bool"),
        (("controller", "law"), None, "controller.law", "expected a string"),
        (("trigger", "c0"), "small", "trigger.c0", "expected a number, got str"),
        (("trigger", "max_interval"), "inf", "trigger.max_interval", "expected a number"),
        (("simulation",), [1, 2], "simulation", "[simulation] must be a table"),
        (("followers",), {"x0": 1}, "followers", "expected an array of [[followers]] tables"),
    ],
)
def test_wrong_type_names_key(path, value, field, expected) -> None:
    data = paper_dict()
    node = data
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}: {expected}")


def test_wrong_type_in_follower_trigger() -> None:
    data = paper_dict()
    data["followers"][1]["trigger"] = {"c0": True}
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    assert err.value.field == "followers[2].trigger.c0"


@pytest.mark.parametrize(
    ("path", "field"),
    [
        (("simulation",), "simulation"),
        (("simulation", "t_end"), "simulation.t_end"),
        (("simulation", "dt"), "simulation.dt"),
        (("graph", "pinning"), "graph.pinning"),
        (("leader", "x0"), "leader.x0"),
        (("followers", 2, "dynamics"), "followers[3].dynamics"),
        (("controller", "tau"), "controller.tau"),
        (("trigger", "rule"), "trigger.rule"),
        (("trigger",), "trigger"),
    ],
)
def test_missing_key_names_key(path, field) -> None:
    data = paper_dict()
    node = data
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    assert err.value.field == field
    assert "missing key" in str(err.value)


def test_state_dimension_is_inferred_and_consistent() -> None:
    data = paper_dict()
    data["followers"][1]["x0"] = [1.0, 2.0]
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    # m comes from the leader: the follower's x0 is what is wrong, not its dynamics.
    assert err.value.field == "followers[2].x0"
    assert "the leader's x0 has 1" in str(err.value)
    data["followers"][1]["dynamics"] = ["0", "0"]
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict(data)
    assert err.value.field == "followers[2].x0"
    s = two_dimensional()
    assert s.m == 2 and s.followers[0].disturbance == ("0", "0")
    followers = list(s.followers)
    followers[0] = Follower(dynamics=["0", "0", "0"], x0=[1.0, 2.0])
    with pytest.raises(ConfigError) as err:
        s.with_overrides(followers=followers)
    assert err.value.field == "followers[1].dynamics" and "needs m = 2 expressions, got 3" in str(err.value)


def test_the_scenario_checks_the_types_of_its_parts() -> None:
    """The typed classes hold values; the scenario made of them checks them (once, in
    Rust) and names the field by its place in the scenario."""
    base = presets.sinha2017()
    bad = Controller(law="paper", K="15", tau=0.5)  # not checked on its own
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(base, controller=bad)
    assert err.value.field == "controller.K" and err.value.path == ("controller", "K")
    assert "expected a number, got str '15'" in str(err.value)
    with pytest.raises(ConfigError) as err:
        base.with_overrides(trigger=Trigger(rule="static", params={"c0": None}))
    assert err.value.field == "trigger.c0"
    with pytest.raises(ConfigError) as err:
        base.with_overrides(followers=[1, 2, 3, 4])
    assert err.value.field == "followers[1]" and err.value.path == ("followers", 1)


def test_rust_side_errors_name_the_field() -> None:
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    with pytest.raises(ConfigError) as err:
        base.with_overrides({"trigger.h": 1e-3}).check()
    assert err.value.field == "trigger.h"
    followers = list(base.followers)
    followers[1] = Follower(dynamics="0", x0=0.0, trigger=Trigger(rule="periodic", params={"c0": 1.0}))
    with pytest.raises(ConfigError) as err:
        etsmc.simulate(base.with_overrides(followers=followers))
    assert err.value.field.startswith("followers[2].trigger.")
    with pytest.raises(ConfigError) as err:
        base.with_overrides(dt=-1.0).check()
    assert err.value.field == "dt" or err.value.field.endswith("dt")


def test_bad_expression_names_field_and_column() -> None:
    s = presets.sinha2017(dt=1e-3, t_end=0.1)
    with pytest.raises(ExpressionError) as err:
        s.with_overrides({"followers[3].dynamics": "-x*cos(t) - sin(x) + @"})
    assert err.value.field == "followers[3].dynamics"
    assert err.value.column == len("-x*cos(t) - sin(x) + @")


def test_invalid_toml_is_a_config_error(tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[simulation]\nt_end = \n")
    with pytest.raises(ConfigError, match="invalid TOML"):
        Scenario.from_toml(path)


def test_unknown_preset_case() -> None:
    with pytest.raises(ConfigError) as err:
        presets.sinha2017("nominl")
    assert err.value.field == "case"
    assert set(presets.CASES) == {
        "nominal", "matched", "mismatched", "formation", "formation_matched", "formation_mismatched"
    }  # fmt: skip


# -- graphs ----------------------------------------------------------------------------

A = np.array([[0, 0, 1, 0], [0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
B = [1.0, 1.0, 0.0, 0.0]


def test_networkx_and_numpy_graphs_agree() -> None:
    G = nx.DiGraph()
    G.add_nodes_from(range(5))
    # (j, i): i receives from j; from node 0 is pinning.
    G.add_edges_from([(0, 1), (0, 2), (3, 1), (2, 3), (3, 4)])
    from_nx = Graph.from_networkx(G)
    from_np = Graph.from_adjacency(A, B)
    assert from_nx.pinning == from_np.pinning
    np.testing.assert_array_equal(from_nx.to_adjacency(), A)
    np.testing.assert_array_equal(from_np.to_adjacency(), A)
    assert Graph.from_networkx(from_np.to_networkx()) == from_nx
    paper = presets.sinha2017(dt=1e-3, t_end=1.0)
    a, b = etsmc.simulate(paper), etsmc.simulate(paper.with_overrides(graph=from_nx))
    np.testing.assert_allclose(a.trajectory["x"].to_numpy(), b.trajectory["x"].to_numpy(), rtol=0, atol=1e-12)
    assert paper.check() == paper.with_overrides(graph=from_nx).check()


def test_networkx_weights_and_bad_graphs() -> None:
    G = nx.DiGraph()
    G.add_weighted_edges_from([(0, 1, 2.0), (1, 2, 0.5)])
    g = Graph.from_networkx(G)
    assert g.pinning == (2.0, 0.0) and g.edges == ((2, 1, 0.5),)
    with pytest.raises(ConfigError):
        Graph.from_networkx(nx.DiGraph([(1, 0), (0, 1)]))
    with pytest.raises(ConfigError):
        Graph.from_networkx(nx.DiGraph([(0, 1), (1, 3)]))  # node 2 missing
    paper = presets.sinha2017()
    one = list(paper.followers)[:1]
    with pytest.raises(ConfigError) as err:
        paper.with_overrides(followers=one, graph=Graph(pinning=[1.0], adjacency=[[0.0]], edges=[]))
    assert err.value.field == "graph"
    with pytest.raises(ConfigError) as err:
        paper.with_overrides(followers=one * 2, graph=Graph.from_adjacency(np.zeros((2, 3)), [1, 1]))
    assert err.value.field == "graph.adjacency[0]"


def test_check_on_the_paper_preset() -> None:
    report = presets.sinha2017().check()
    assert isinstance(report, etsmc.GraphReport)
    assert report.reachable and report.unreachable == ()
    eig = sorted(report.eig_l, key=lambda z: z.real)
    np.testing.assert_allclose([z.real for z in eig], [0, 1, 1, 1], atol=1e-6)
    np.testing.assert_allclose([z.imag for z in eig], 0, atol=1e-6)
    assert report.lambda2 == pytest.approx(1.0, abs=1e-6)
    assert any("beta" in w for w in report.warnings)
    assert not any("beta" in w for w in presets.sinha2017().with_overrides(trigger__beta=0.5).check().warnings)


def test_unreachable_followers_are_reported_then_refused() -> None:
    s = presets.sinha2017(dt=1e-3, t_end=0.1).with_overrides(graph=Graph.from_adjacency(A, [1, 0, 0, 0]))
    report = s.check()
    assert not report.reachable and report.unreachable == (2, 3, 4)
    with pytest.raises(GraphError) as err:
        etsmc.simulate(s)
    assert list(err.value.unreachable) == [2, 3, 4]


def test_scenario_is_immutable_and_copyable() -> None:
    s = presets.sinha2017()
    with pytest.raises(AttributeError):
        s.dt = 1.0  # type: ignore[misc]
    assert copy.deepcopy(s) == s


def test_divergence_is_a_simulation_error_with_the_partial_run() -> None:
    s = presets.sinha2017(dt=1e-3, t_end=2.0).with_overrides({"leader.dynamics": "x^2", "leader.x0": 1.0})
    with pytest.raises(etsmc.SimulationError) as err:
        etsmc.simulate(s)
    assert err.value.agent == 0 and 0.9 < err.value.t < 1.1 and not math.isfinite(err.value.value)
    partial = etsmc.Result(err.value.partial, s)
    assert 0.9 < partial.trajectory["t"].max() < err.value.t


def test_a_list_entry_named_by_a_key_says_how_to_name_it() -> None:
    """``followers.1.dynamics`` names follower 1 with a key: the error says the list's
    entries take a position in brackets and gives the path to write."""
    base = presets.sinha2017()
    with pytest.raises(ConfigError) as info:
        base.with_overrides({"followers.1.dynamics": "-x"})
    assert info.value.field == "followers.1"
    assert "named by position" in str(info.value) and "write followers[1].dynamics" in str(info.value)
    assert "not a table or a list" not in str(info.value)
    # As keywords (``__`` for the dot) a position cannot be written: the hint says where to.
    with pytest.raises(ConfigError) as info:
        base.with_overrides(followers__1__x0=2.0)
    assert "write followers[1].x0 (as a key of the overrides dict" in str(info.value)
    fixed = base.with_overrides({"followers[1].dynamics": "-x"})  # the path it gives works
    assert fixed.followers[0].dynamics == ("-x",)


def test_an_unknown_first_key_of_an_override_lists_the_sections_and_short_names() -> None:
    base = presets.sinha2017(dt=1e-3, t_end=0.01)
    with pytest.raises(ConfigError) as info:
        base.with_overrides(dtt=1.0)
    assert info.value.field == "dtt"
    message = str(info.value)
    assert message.startswith("dtt: unknown key 'dtt'")
    assert all(name in message for name in ("controller", "trigger", "dt", "t_end", "record_every"))
    assert base.with_overrides(dt=2e-3).dt == 2e-3  # the short name it lists works


def test_a_sweep_given_one_run_as_a_dict_says_a_dict_is_a_grid() -> None:
    base = presets.sinha2017(dt=1e-3, t_end=0.01)
    with pytest.raises(ConfigError) as info:
        etsmc.sweep(base, {"controller.K": 5.0})
    assert info.value.field == "controller.K"
    assert str(info.value).startswith("controller.K: expected a list of values, got float 5.0 (a dict of overrides is a grid")
    assert etsmc.sweep(base, [{"controller.K": 5.0}]).height == 1  # as it says


def test_a_grid_over_trigger_rules_key_by_key_says_to_list_whole_triggers(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[grid.trigger]\nrule = ["periodic", "static"]\n')
    with pytest.raises(ConfigError) as info:
        etsmc.sweeps.load_grid(bad)
    assert info.value.field == "trigger.rule" and "list whole triggers" in str(info.value)
    good = tmp_path / "good.toml"
    good.write_text('[grid]\ntrigger = [{rule = "periodic", h = 0.01}, {rule = "static", c0 = 0.1}]\n')
    frame = etsmc.sweep(presets.sinha2017(dt=1e-3, t_end=0.05), etsmc.sweeps.load_grid(good))
    assert frame["trigger.rule"].to_list() == ["periodic", "static"] and frame["error"].is_null().all()
