"""A chain of ``with_overrides`` keeps what it set, not every call: an override that a
later one replaces is dropped, and the scenario is what the last values say; a keyword
scenario is read once."""

from __future__ import annotations

import dataclasses

import pytest

import etsmc
from etsmc import Controller, Trigger, presets


def test_a_chain_of_one_key_keeps_one_override():
    base = presets.sinha2017(dt=1e-3, t_end=0.5)
    s = base
    for i in range(300):
        s = s.with_overrides({"controller.K": 5.0 + i})
    _, applied = s._source
    assert applied == [("controller.K", 304.0)]
    assert s == dataclasses.replace(base, controller=dataclasses.replace(base.controller, K=304.0))
    assert s.controller.K == 304.0


def test_a_mixed_chain_is_the_scenario_its_last_values_say():
    base = presets.sinha2017(dt=1e-3, t_end=0.5)
    s = (
        base.with_overrides({"controller.K": 1.0})
        .with_overrides(controller={"law": "cancel", "K": 3.0, "tau": 0.5})
        .with_overrides(controller__K=7.0)
        .with_overrides(dt=2e-3)
        .with_overrides({"simulation.dt": 1e-3 / 2})
        .with_overrides({"trigger.c0": 1e-3})
        .with_overrides(trigger={"rule": "periodic", "h": 1e-2})
        .with_overrides({"trigger.h": 2e-2})
        .with_overrides({"graph.pinning[2]": 1.0})
    )
    # Written by hand from the calls: the last controller table with K = 7, dt from the
    # full path (the short name before it is replaced), the periodic trigger with h = 0.02,
    # pinning entry 2 of the list (0-based, as the tree's list; follower 3) set to 1.
    pinning = list(base.graph.pinning)
    assert pinning[2] == 0.0
    pinning[2] = 1.0
    expected = dataclasses.replace(
        base,
        controller=Controller(law="cancel", K=7.0, tau=0.5),
        dt=5e-4,
        trigger=Trigger.periodic(2e-2),
        graph=etsmc.Graph.from_adjacency(base.graph.to_adjacency(), pinning=pinning),
    )
    assert s == expected
    _, applied = s._source
    assert [k for k, _ in applied] == ["controller", "controller.K", "simulation.dt", "trigger", "trigger.h", "graph.pinning[2]"]
    # The same run as the scenario written out.
    a = etsmc.simulate(s.with_overrides(t_end=0.05)).trajectory
    b = etsmc.simulate(expected.with_overrides(t_end=0.05)).trajectory
    assert a.equals(b)


def test_overrides_of_followers_are_all_kept_and_give_the_last_values():
    base = presets.sinha2017(dt=1e-3, t_end=0.5)
    s = base.with_overrides({"followers[2].x0": 1.0}).with_overrides({"followers[2].x0": 2.0})
    assert s.followers[1].x0 == (2.0,)
    assert s.followers[0] == base.followers[0]
    assert [k for k, _ in s._source[1]] == ["followers[2].x0", "followers[2].x0"]


def test_a_keyword_located_scenario_is_read_once(monkeypatch: pytest.MonkeyPatch):
    import etsmc.scenario as module

    calls: list[str] = []
    real = module._etsmc.Spec

    class Counting:
        def __new__(cls, *args):
            calls.append("Spec")
            return real(*args)

        @staticmethod
        def read(*args):
            calls.append("read")
            return real.read(*args)

    monkeypatch.setattr(module._etsmc, "Spec", Counting)
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    calls.clear()
    located = dataclasses.replace(base, events="located")
    assert calls == ["read"]
    # The reader's defaults filled in, as the file read back says.
    assert located.method == "dopri5" and located.rtol == 1e-8 and located.event_tol == 1e-10
    calls.clear()
    dataclasses.replace(base, t_end=0.2)
    assert calls == ["Spec"]


def test_a_replaced_leader_is_kept_for_the_follower_overrides_after_it():
    # A follower's override reads the state dimension from the leader's x0 as it is
    # then: the leader that made m = 2 must stay before them when a later one replaces it.
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    leader = {"dynamics": ["x[1]", "-x[0]"], "x0": [1.0, 0.0], "disturbance": ["0", "0"]}
    planar = {"leader": leader}
    for i in range(1, 5):
        planar |= {
            f"followers[{i}].x0": [float(i), 0.0],
            f"followers[{i}].dynamics": ["x[1]", "-x[0]"],
            f"followers[{i}].disturbance": ["0", "0"],
        }
    s = base.with_overrides(planar).with_overrides({"followers[1].offset[1]": 0.5})
    s = s.with_overrides({"leader": dict(leader, x0=[2.0, 0.0])})
    assert s.m == 2
    assert s.leader.x0 == (2.0, 0.0)
    assert s.followers[0].offset == (0.0, 0.5)
    assert [k for k, _ in s._source[1]].count("leader") == 2


@pytest.mark.parametrize(
    ("bad", "field"),
    [("controller.K.x", "controller.K.x"), ("graph.pinning[99]", "graph.pinning[99]")],
)
def test_an_override_replaced_in_the_same_call_is_still_checked(bad: str, field: str):
    base = presets.sinha2017(dt=1e-3, t_end=0.1)
    head = bad.split(".")[0]
    with pytest.raises(etsmc.ConfigError) as err:
        base.with_overrides({bad: 1.0, head: base.to_dict()[head]})
    assert err.value.field == field
