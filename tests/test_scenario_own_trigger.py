"""A follower's (or a kind's) own trigger without ``rule`` follows the scenario's
``[trigger]`` (docs/scenario.md, "A follower's own trigger"): only the keys it writes
are its own. Every copy of such a scenario (its dict, its TOML file, a pickle, a
``dataclasses.replace``) keeps that, so a later ``trigger.*`` override changes the keys
it did not write in all of them alike; and a trigger the graph refuses is named in the
table that holds the key at fault.
"""

from __future__ import annotations

import dataclasses
import pickle
import tomllib
from pathlib import Path
from typing import Any

import pytest

import etsmc
from etsmc import ConfigError, FollowerKind, FollowerTable, Scenario, presets

#: The paper's c1 (its trigger, eq. 27), which follower 2 does not write.
PAPER_C1 = 0.2499


def _partial() -> Scenario:
    d = presets.sinha2017(dt=1e-3, t_end=0.05).to_dict()
    d["followers"][1]["trigger"] = {"c0": 1e-3}
    return Scenario.from_dict(d)


def _copies(a: Scenario, tmp_path: Path) -> dict[str, Scenario]:
    return {
        "read": a,
        "dict": Scenario.from_dict(a.to_dict()),
        "toml": Scenario.from_toml(_write(a, tmp_path / "s.toml")),
        "pickle": pickle.loads(pickle.dumps(a)),
        "replace": dataclasses.replace(a),
    }


def _write(s: Scenario, path: Path) -> Path:
    s.to_toml(path)
    return path


def _runs(s: Scenario) -> list[Any]:
    """The followers' triggers as the core reads them (what runs)."""
    return [f["trigger"] for f in etsmc._etsmc.Spec.read(*s._source)[1]["followers"]]


def test_the_reproduction_a_dict_copy_follows_a_trigger_override_as_the_original() -> None:
    a = _partial()
    b = Scenario.from_dict(a.to_dict())
    assert a == b
    for s in (a, b):
        changed = s.with_overrides({"trigger.c1": 0.1})
        assert changed.followers[1].trigger.params["c1"] == 0.1
        assert changed.followers[1].trigger.params["c0"] == 1e-3
        assert _runs(changed)[1]["params"]["c1"] == 0.1
        assert changed.followers[0].trigger is None  # follows [trigger] as a whole
    assert a.with_overrides({"trigger.c1": 0.1}) == b.with_overrides({"trigger.c1": 0.1})


def test_every_copy_keeps_the_trigger_as_written(tmp_path: Path) -> None:
    a = _partial()
    assert a.followers[1].trigger.own == ("c0",)
    assert a.to_dict()["followers"][1]["trigger"] == {"c0": 1e-3}
    assert tomllib.loads(a.to_toml())["followers"][1]["trigger"] == {"c0": 1e-3}
    for name, s in _copies(a, tmp_path).items():
        assert s == a, name
        assert s.followers[1].trigger.own == ("c0",), name
        changed = s.with_overrides({"trigger.c1": 0.1, "trigger.max_interval": 0.5})
        own = changed.followers[1].trigger
        assert (own.params["c1"], own.params["c0"], own.max_interval) == (0.1, 1e-3, 0.5), name
        assert _runs(changed)[1]["params"]["c1"] == 0.1, name
        assert _runs(changed)[1]["max_interval"] == 0.5, name
        assert changed == a.with_overrides({"trigger.c1": 0.1, "trigger.max_interval": 0.5}), name


def test_a_follower_that_follows_trigger_is_not_one_with_the_same_numbers_of_its_own(tmp_path: Path) -> None:
    a = _partial()
    follows = a.followers[1].trigger
    full = dataclasses.replace(follows, own=None)
    assert full.params == follows.params and full.rule == follows.rule == "sinha2017"
    assert full != follows and hash(full) != hash(follows)
    assert "own=('c0',)" in repr(follows) and "own" not in repr(full)
    followers = list(a.followers)
    followers[1] = dataclasses.replace(followers[1], trigger=full)
    b = dataclasses.replace(a, followers=followers)
    assert b != a
    assert b.to_dict()["followers"][1]["trigger"]["rule"] == "sinha2017"
    for name, s in _copies(b, tmp_path).items():
        assert s == b, name
        kept = s.with_overrides({"trigger.c1": 0.1}).followers[1].trigger
        assert kept.params["c1"] == PAPER_C1 and kept.own is None, name


def _table(kind_trigger: dict[str, Any], *, signal: str = "tracking", law: str = "cancel") -> Scenario:
    """The paper's four followers as a table of two kinds (kind 1 for followers 3 and 4,
    with its own trigger ``kind_trigger``); the scenario's trigger on ``signal``."""
    d = presets.sinha2017(dt=1e-3, t_end=0.05).to_dict()
    fs = d["followers"]
    d["followers"] = {
        "kinds": [
            {"dynamics": fs[0]["dynamics"]},
            {"dynamics": fs[2]["dynamics"], "trigger": kind_trigger},
        ],
        "kind": [0, 0, 1, 1],
        "x0": [f["x0"] for f in fs],
    }
    d["trigger"]["signal"] = signal
    d["controller"]["law"] = law
    return Scenario.from_dict(d)


def test_a_kinds_trigger_without_rule_keeps_following_in_every_copy(tmp_path: Path) -> None:
    a = _table({"c0": 1e-3})
    assert isinstance(a.followers, FollowerTable)
    kind = a.followers.kinds[1]
    assert kind.trigger.own == ("c0",)
    assert a.to_dict()["followers"]["kinds"][1]["trigger"] == {"c0": 1e-3}
    for name, s in _copies(a, tmp_path).items():
        assert s == a, name
        changed = s.with_overrides({"trigger.c1": 0.1}).followers.kinds[1].trigger
        assert (changed.params["c1"], changed.params["c0"]) == (0.1, 1e-3), name
    full = FollowerKind(dynamics=kind.dynamics, trigger=dataclasses.replace(kind.trigger, own=None))
    t = a.followers
    b = dataclasses.replace(a, followers=FollowerTable(kinds=[t.kinds[0], full], kind=t.kind, x0=t.x0))
    assert b != a
    assert b.with_overrides({"trigger.c1": 0.1}).followers.kinds[1].trigger.params["c1"] == PAPER_C1


def test_the_scenario_toml_of_a_run_keeps_the_trigger_as_written(tmp_path: Path, capsys: Any) -> None:
    from etsmc.cli import main

    a = _partial()
    out = tmp_path / "out"
    assert main(["run", str(_write(a, tmp_path / "s.toml")), "--out", str(out)]) == 0
    capsys.readouterr()
    text = (out / "scenario.toml").read_text(encoding="utf-8")
    assert tomllib.loads(text)["followers"][1]["trigger"] == {"c0": 1e-3}
    ran = Scenario.from_toml(out / "scenario.toml")
    assert ran == a
    assert ran.with_overrides({"trigger.c1": 0.1}).followers[1].trigger.params["c1"] == 0.1


# -- a trigger the graph refuses, named where the key at fault was written ------------
#
# Follower 3 of the paper's graph is not pinned: under the local law it cannot use the
# tracking error (docs/scenario.md). Follower 4 (not pinned either) always runs on sigma.

REFUSAL = "a tracking-error trigger needs the leader's state"


def _list(own: dict[str, Any], signal: str) -> Scenario:
    d = presets.sinha2017(dt=1e-3, t_end=0.05).to_dict()
    d["controller"]["law"] = "local"
    d["trigger"]["signal"] = signal
    d["followers"][2]["trigger"] = own
    d["followers"][3]["trigger"] = {"signal": "sigma"}
    return Scenario.from_dict(d)


def test_an_inherited_signal_of_a_list_followers_trigger_is_named_in_trigger() -> None:
    with pytest.raises(ConfigError) as err:
        _list({"c0": 1e-3}, "tracking")
    assert err.value.field == "trigger.signal" and err.value.path == ("trigger", "signal")
    assert str(err.value).startswith(f"trigger.signal: follower 3: {REFUSAL}")


def test_a_signal_a_list_followers_trigger_wrote_is_named_in_its_own() -> None:
    with pytest.raises(ConfigError) as err:
        _list({"c0": 1e-3, "signal": "tracking"}, "sigma")
    assert err.value.field == "followers[3].trigger.signal"
    assert err.value.path == ("followers", 3, "trigger", "signal")
    assert str(err.value).startswith(f"followers[3].trigger.signal: {REFUSAL}")


def test_an_inherited_signal_of_a_kinds_trigger_is_named_in_trigger() -> None:
    with pytest.raises(ConfigError) as err:
        _table({"c0": 1e-3}, signal="tracking", law="local")
    assert err.value.field == "trigger.signal"
    assert str(err.value).startswith(f"trigger.signal: follower 3: {REFUSAL}")


def test_a_signal_a_kinds_trigger_wrote_is_named_in_the_kind() -> None:
    with pytest.raises(ConfigError) as err:
        _table({"c0": 1e-3, "signal": "tracking"}, signal="sigma", law="local")
    assert err.value.field == "followers.kinds[1].trigger.signal"
    assert str(err.value).startswith(f"followers.kinds[1].trigger.signal: follower 3: {REFUSAL}")


def test_an_override_that_makes_the_inherited_signal_refused_names_trigger() -> None:
    ok = _list({"c0": 1e-3}, "sigma")
    with pytest.raises(ConfigError) as err:
        ok.with_overrides({"trigger.signal": "tracking"})
    assert err.value.field == "trigger.signal"
    assert str(err.value).startswith(f"trigger.signal: follower 3: {REFUSAL}")
