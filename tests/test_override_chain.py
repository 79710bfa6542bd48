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
