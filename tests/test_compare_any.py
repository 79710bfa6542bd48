"""compare_triggers on any scenario, its default triggers from the scenario's step, the CLI
with a scenario file, and plot_compare on any frame with the columns it documents."""

from __future__ import annotations

import dataclasses

import polars as pl
import pytest

import etsmc
from etsmc import (
    ConfigError, Controller, Follower, FollowerKind, FollowerTable, Graph, Leader, Scenario, Trigger, compare,
    generators, presets,
)  # fmt: skip
from etsmc.cli import main
from etsmc.sweeps import grid

PNG = b"\x89PNG\r\n\x1a\n"


def chain(**changes) -> Scenario:
    """Not the paper's example: three followers in a chain, dt = 2e-3, T = 1 (500 steps)."""
    s = Scenario(
        leader=Leader(dynamics="cos(t)", x0=0.0),
        followers=[Follower(dynamics="-x", x0=1.0), Follower(dynamics="0.5*sin(x)", x0=-2.0),
                   Follower(dynamics="0", x0=3.0)],
        graph=Graph.from_edges([(2, 1, 1.0), (3, 2, 1.0)], [1, 0, 0]),
        controller=Controller(law="paper", K=5.0, tau=0.5),
        trigger=Trigger.static(1e-3),
        t_end=1.0,
        dt=2e-3,
    )  # fmt: skip
    return dataclasses.replace(s, **changes)


def periodic_events(n: int, steps: int, every: int) -> int:
    """periodic(every * dt) over `steps` steps: steps 0, every, 2 every, ... for each follower."""
    return n * (steps // every + 1)


def test_any_scenario_with_default_triggers_from_its_step() -> None:
    frame = compare.compare_triggers(chain())
    assert frame["error"].null_count() == frame.height
    periodic = frame.filter(pl.col("family") == "periodic").sort("h")
    # Periods of 1, 2, 5, ..., 500 steps of 2e-3 (1000 steps is past T = 1).
    every = [1, 2, 5, 10, 20, 50, 100, 200, 500]
    assert periodic["h"].to_list() == pytest.approx([2e-3 * m for m in every], rel=1e-12)
    # By hand: 3 followers x (500 // m + 1) events: 1503, 753, 303, 153, 78, 33, 18, 9, 6.
    assert periodic["events_total"].to_list() == [periodic_events(3, 500, m) for m in every]
    assert periodic["events_total"].to_list() == [1503, 753, 303, 153, 78, 33, 18, 9, 6]
    assert set(frame["family"]) == set(compare.FAMILIES)


def test_the_scenario_keeps_its_law_unless_told() -> None:
    s = chain()
    assert compare.base_scenario(s) is s
    assert compare.base_scenario(s, law="cancel").controller.law == "cancel"
    assert compare.base_scenario(s, dt=1e-3).dt == 1e-3
    paper = compare.base_scenario()
    assert (paper.dt, paper.t_end, paper.controller.law) == (1e-3, 10.0, "cancel")
    # The law matters: the same triggers, another law, other errors.
    grids = {"periodic": {"h": [0.02]}}
    own = compare.compare_triggers(s, grids)
    cancel = compare.compare_triggers(s, grids, law="cancel")
    assert own["events_total"].to_list() == cancel["events_total"].to_list() == [153]
    assert own["rms_error_tail_max"].item() != cancel["rms_error_tail_max"].item()


def test_explicit_triggers_dt_and_refusals() -> None:
    frame = compare.compare_triggers(chain(), {"periodic": {"h": [0.01]}}, dt=1e-3)
    assert frame["events_total"].to_list() == [periodic_events(3, 1000, 10)]
    with pytest.raises(ConfigError, match="triggers: unknown trigger family 'bang'"):
        compare.compare_triggers(chain(), {"bang": {}})
    with pytest.raises(ConfigError, match="not both"):
        compare.compare_triggers(chain(), {"periodic": {"h": [0.01]}}, grids={"periodic": {"h": [0.01]}})
    s = chain()
    second = dataclasses.replace(s.followers[1], trigger=Trigger.periodic(0.1))
    own = dataclasses.replace(s, followers=[s.followers[0], second, s.followers[2]])
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(own)
    assert err.value.field == "followers[2].trigger"
    with pytest.raises(ConfigError, match="scenario"):
        compare.compare_triggers("scenario.toml")  # type: ignore[arg-type]


def test_cli_compare_triggers_on_a_scenario_file(tmp_path, capsys) -> None:
    path = tmp_path / "chain.toml"
    chain().to_toml(path)
    out = tmp_path / "out"
    assert main(["compare-triggers", str(path), "--out", str(out), "--t-end", "0.5"]) == 0
    assert (out / "compare.png").read_bytes()[:8] == PNG
    frame = pl.read_parquet(out / "compare.parquet")
    periodic = frame.filter(pl.col("family") == "periodic").sort("h")
    assert periodic["events_total"].to_list() == [periodic_events(3, 250, m) for m in (1, 2, 5, 10, 20, 50, 100, 200)]
    printed = capsys.readouterr().out
    assert "| family" in printed and "wrote" in printed


def test_plot_compare_on_a_sweep_frame_and_missing_columns(tmp_path) -> None:
    s = chain()
    frame = etsmc.sweep(s, [{"trigger": Trigger.periodic(h)} for h in (0.004, 0.02, 0.1)])
    assert "family" not in frame.columns and "pareto" not in frame.columns
    fig = compare.plot_compare(frame, path=tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").read_bytes()[:8] == PNG
    assert fig.axes[0].get_legend_handles_labels()[1] == ["runs"]
    with pytest.raises(ConfigError) as err:
        compare.plot_compare(frame.drop("rms_error_tail_max"))
    assert err.value.field == "frame" and "'rms_error_tail_max'" in str(err.value)
    with pytest.raises(ConfigError, match="'events_total', 'rms_error_tail_max'"):
        compare.plot_compare(pl.DataFrame({"family": ["periodic"]}))


# ----------------------------------------------------------------------------- own triggers


def test_an_own_trigger_is_named_as_the_scenario_check_names_the_follower() -> None:
    s = chain()
    for k in range(3):  # list position k is follower k + 1 (docs/scenario.md)
        followers = list(s.followers)
        followers[k] = dataclasses.replace(followers[k], trigger=Trigger.periodic(0.1))
        with pytest.raises(ConfigError) as err:
            compare.compare_triggers(dataclasses.replace(s, followers=followers))
        assert err.value.field == f"followers[{k + 1}].trigger"
        assert str(err.value).startswith(f"followers[{k + 1}].trigger: compare_triggers sets one trigger")
        # The scenario's own check names the same follower for a bad value of that trigger.
        followers[k] = dataclasses.replace(followers[k], trigger=Trigger.periodic(-0.1))
        with pytest.raises(ConfigError) as rust:
            dataclasses.replace(s, followers=followers)
        assert rust.value.field.startswith(f"followers[{k + 1}].trigger")
    # A table's kinds are numbered from 0, as in the scenario's check.
    kinds = [FollowerKind(dynamics="-x"), FollowerKind(dynamics="0", trigger=Trigger.periodic(0.1))]
    table = dataclasses.replace(s, followers=FollowerTable(kinds=kinds, kind=[0, 1, 0], x0=[1.0, -2.0, 3.0]))
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(table)
    assert err.value.field == "followers.kinds[1].trigger"
    kinds[1] = FollowerKind(dynamics="0", trigger=Trigger.periodic(-0.1))
    with pytest.raises(ConfigError) as rust:
        dataclasses.replace(s, followers=FollowerTable(kinds=kinds, kind=[0, 1, 0], x0=[1.0, -2.0, 3.0]))
    assert rust.value.field.startswith("followers.kinds[1].trigger")


# ----------------------------------------------------------------------------- the signal


def swarm(n: int = 50) -> Scenario:
    """generators.swarm: law local, signal sigma (its unpinned followers do not know the leader)."""
    s = generators.swarm(n)
    assert (s.controller.law, s.trigger.signal) == ("local", "sigma")
    return s


def events_of(s: Scenario, trigger: Trigger) -> int:
    return int(etsmc.simulate(s.with_overrides({"trigger": trigger}), record="summary").summary()["events"].sum())


def test_a_local_scenario_is_compared_on_its_own_signal() -> None:
    s = swarm()
    frame = compare.compare_triggers(s)
    assert frame.height == 104 and frame["error"].null_count() == 104
    assert set(frame["family"]) == set(compare.FAMILIES)
    # Eq. (27) on sigma is not the paper's rule (which watches the tracking error).
    assert not frame["paper"].any()
    # Each family keeps its mode; only the signal is the scenario's: a run's events are
    # those of the single run of that trigger on sigma.
    for family, params, mode in [("static", {"c0": 0.1}, "level"), ("relative", {"delta": 0.5, "c0": 1e-3}, "gap"),
                                 ("sinha2017", compare.PAPER_RULE, "level")]:  # fmt: skip
        row = frame.filter((pl.col("family") == family) & (pl.col("label") == compare_label(params)))
        assert row.height == 1
        alone = events_of(s, Trigger(rule=family, params=dict(params), signal="sigma", mode=mode))
        assert row["events_total"].item() == alone
        if mode == "level":  # the other mode gives other events: the mode was kept
            assert alone != events_of(s, Trigger(rule=family, params=dict(params), signal="sigma", mode="gap"))


def compare_label(params) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in params.items())


def test_a_signal_the_law_cannot_use_is_refused_before_any_run(monkeypatch) -> None:
    def no_run(*args, **kwargs):
        raise AssertionError("a run was started")

    monkeypatch.setattr(compare, "sweep", no_run)
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(swarm(), signal="tracking")
    # The scenario's trigger (no follower has one of its own): named there, with the follower.
    assert err.value.field == "trigger.signal"
    assert str(err.value).startswith("trigger.signal: follower 1: a tracking-error trigger needs the leader's state")
    assert "not pinned" in str(err.value)
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(swarm(), {"periodic": {"h": [0.01]}}, signal="tracking")
    assert err.value.field == "trigger.signal"
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(chain(), signal="bogus")
    assert err.value.field == "trigger.signal" and 'unknown signal "bogus"' in str(err.value)
    # The paper's example under the local law: its unpinned followers 3 and 4 cannot use
    # the tracking error (its own signal).
    with pytest.raises(ConfigError) as err:
        compare.compare_triggers(law="local", dt=1e-2, t_end=0.1)
    assert err.value.field == "trigger.signal" and "follower 3:" in str(err.value)


def test_the_signal_argument_overrides_the_scenarios() -> None:
    grids = {"static": {"c0": [1e-2]}, "sinha2017": {k: [v] for k, v in compare.PAPER_RULE.items()}}
    base = compare.base_scenario(dt=1e-3, t_end=1.0)
    assert base.trigger.signal == "tracking"
    tracking = compare.compare_triggers(base, grids)
    sigma = compare.compare_triggers(base, grids, signal="sigma")
    assert tracking["family"].to_list() == sigma["family"].to_list() == ["sinha2017", "static"]
    assert tracking["paper"].to_list() == [True, False]
    assert sigma["paper"].to_list() == [False, False]
    for frame, signal in ((tracking, "tracking"), (sigma, "sigma")):
        assert frame["events_total"].to_list() == [
            events_of(base, Trigger(rule="sinha2017", params=compare.PAPER_RULE, signal=signal, mode="level")),
            events_of(base, Trigger(rule="static", params={"c0": 1e-2}, signal=signal, mode="level")),
        ]
    assert tracking["events_total"].to_list() != sigma["events_total"].to_list()
    # A local scenario on sigma by its own choice, the same as asked for.
    s = swarm(12)
    assert compare.compare_triggers(s, grids).equals(compare.compare_triggers(s, grids, signal="sigma"))


def test_a_bad_parameter_of_the_first_run_is_that_runs_error() -> None:
    frame = compare.compare_triggers(chain(), {"static": {"c0": [-1.0, 1e-3]}})
    assert frame["error"][0] is not None and "c0" in frame["error"][0]
    assert frame["error"][1] is None and frame["events_total"][1] > 0


# ----------------------------------------------------------------------------- the default grid


def test_the_default_grid_holds_the_papers_rule() -> None:
    # The numbers of eq. (27) as the paper prints them, written here by hand (not read from etsmc).
    assert compare.PAPER_RULE == {"g1": 0.8, "g2": 0.8, "c0": 1e-4, "c1": 0.2499, "beta": 1.0}
    points = grid(compare.DEFAULT_GRIDS["sinha2017"])
    assert sum(p == compare.PAPER_RULE for p in points) == 1
    assert len(points) == 18
    assert sum(len(grid(g)) for g in compare.DEFAULT_GRIDS.values()) == 104


# ----------------------------------------------------------------------------- the CLI


def blows_up() -> Scenario:
    """x' = x^3 from x = 1 under the cancel law: a long hold (periodic h = 0.5, 1) lets it
    escape to infinity before T = 1; every shorter hold and every other family holds it."""
    return Scenario(
        leader=Leader(dynamics="0", x0=0.0),
        followers=[Follower(dynamics="x*x*x", x0=1.0)],
        graph=Graph.from_edges([], [1]),
        controller=Controller(law="cancel", K=5.0, tau=0.5),
        trigger=Trigger.static(1e-3),
        t_end=1.0,
        dt=1e-2,
    )


def test_cli_compare_triggers_prints_failed_runs_and_exits_2(tmp_path, capsys) -> None:
    path = tmp_path / "blows.toml"
    blows_up().to_toml(path)
    out = tmp_path / "out"
    assert main(["compare-triggers", str(path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    frame = pl.read_parquet(out / "compare.parquet")  # written all the same
    assert (out / "compare.png").read_bytes()[:8] == PNG
    assert frame.equals(compare.compare_triggers(blows_up()))
    failed = frame.filter(pl.col("error").is_not_null())
    assert 0 < failed.height < frame.height
    for family, label, error in failed.select("family", "label", "error").iter_rows():
        assert "became" in error and "inf" in error
        assert f"{family} {label}: error: {error}\n" in captured.out  # in full
    assert captured.out.count(": error: ") == failed.height
    assert f"{frame.height} runs, {failed.height} failed; wrote" in captured.out
    assert captured.err == (
        f"error: {failed.height} of {frame.height} runs failed (their errors above); "
        f"wrote all runs to {out / 'compare.parquet'}\n"
    )


def test_cli_compare_triggers_signal(tmp_path, capsys) -> None:
    path = tmp_path / "swarm.toml"
    generators.swarm(12, t_end=0.1).to_toml(path)
    # Its own signal (sigma): every run works.
    assert main(["compare-triggers", str(path), "--out", str(tmp_path / "own")]) == 0
    captured = capsys.readouterr()
    assert ": error:" not in captured.out and captured.err == ""
    own = pl.read_parquet(tmp_path / "own" / "compare.parquet")
    assert own.height > 0 and own["error"].null_count() == own.height
    # The tracking error: refused before any run, nothing written.
    out = tmp_path / "tracking"
    assert main(["compare-triggers", str(path), "--out", str(out), "--signal", "tracking"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: trigger.signal: follower 1: a tracking-error trigger needs the leader's state")
    assert err.count("\n") == 1 and not out.exists()
    # The paper's example on sigma: its frame is the Python call's.
    out = tmp_path / "sigma"
    args = ["compare-triggers", "--out", str(out), "--dt", "1e-2", "--t-end", "0.5", "--signal", "sigma"]
    assert main(args) == 0
    expected = compare.compare_triggers(presets.sinha2017(dt=1e-2, t_end=0.5), law="cancel", signal="sigma")
    assert pl.read_parquet(out / "compare.parquet").equals(expected)
    with pytest.raises(SystemExit) as exit_:
        main([*args[:-2], "--signal", "bogus"])
    assert exit_.value.code == 2 and "--signal" in capsys.readouterr().err


def test_cli_compare_triggers_where_every_run_fails(tmp_path, capsys) -> None:
    # sqrt(x - 2) from x = 1 is NaN from the first step whatever the trigger.
    s = dataclasses.replace(chain(dt=1e-2), followers=[Follower(dynamics="sqrt(x - 2)", x0=1.0), *chain().followers[1:]])
    path = tmp_path / "nan.toml"
    s.to_toml(path)
    out = tmp_path / "out"
    assert main(["compare-triggers", str(path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    # The default grid at dt = 1e-2, T = 1: 18 + 10 + 15 + 24 + 27 runs and the periods of
    # 1, 2, 5, 10, 20, 50, 100 steps.
    runs = 18 + 10 + 15 + 24 + 27 + 7
    frame = pl.read_parquet(out / "compare.parquet")
    assert frame.height == runs and frame["error"].null_count() == 0
    assert (out / "compare.png").read_bytes()[:8] == PNG
    lines = [line for line in captured.out.splitlines() if ": error: " in line]
    assert len(lines) == 20 and all("became NaN" in line for line in lines)
    assert lines[0] == f"sinha2017 {frame['label'][0]}: error: {frame['error'][0]}"
    assert f"... and {runs - 20} more failed runs: see the error column of {out / 'compare.parquet'}" in captured.out
    assert f"{runs} runs, {runs} failed" in captured.out
    assert captured.err.startswith(f"error: {runs} of {runs} runs failed")


def test_plot_compare_of_a_frame_where_every_run_failed(tmp_path) -> None:
    frame = compare.compare_triggers(chain(), {"static": {"c0": [-1.0, -2.0]}})
    assert frame["error"].null_count() == 0
    fig = compare.plot_compare(frame, path=tmp_path / "none.png")  # no warning (an error under pytest)
    assert (tmp_path / "none.png").read_bytes()[:8] == PNG
    assert fig.axes[0].get_legend() is None
    assert [t.get_text() for t in fig.axes[0].texts] == ["no run finished"]
