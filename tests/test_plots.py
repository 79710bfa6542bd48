"""Plot helpers: given axes, saved files, and results without the needed frames."""

from __future__ import annotations

import pytest

import etsmc
from etsmc import plots, presets


@pytest.fixture(scope="module")
def result() -> etsmc.Result:
    return etsmc.simulate(presets.sinha2017("formation", dt=1e-3, t_end=1.0))


def test_draws_on_given_axes(result: etsmc.Result, tmp_path) -> None:
    from matplotlib.figure import Figure

    fig = Figure()
    ax_states, ax_errors, ax_ticks = fig.subplots(1, 3)
    assert plots.plot_states(result, ax=ax_states) is fig
    assert plots.plot_errors(result, ax=ax_errors) is fig
    assert plots.plot_sampling_instants(result, ax=ax_ticks, path=tmp_path / "s.png") is fig
    assert len(ax_states.get_lines()) == 5  # four followers and the leader
    assert (tmp_path / "s.png").stat().st_size > 0
    panels = Figure().subplots(4, 1)
    assert plots.plot_inter_event(result, ax=panels) is panels[0].figure
    with pytest.raises(ValueError, match="expected 4 axes"):
        plots.plot_inter_event(result, ax=panels[:2])


def test_inter_event_points_are_the_events(result: etsmc.Result) -> None:
    fig = plots.plot_inter_event(result)
    for agent, ax in enumerate(fig.axes, start=1):
        points = ax.get_lines()[0].get_xydata()
        assert len(points) == result.events.filter(etsmc_agent(agent)).height - 1


def etsmc_agent(agent: int):
    import polars as pl

    return pl.col("agent") == agent


def test_needs_the_right_frames() -> None:
    summary_only = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.2), record="summary")
    events_only = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.2), record="events")
    with pytest.raises(ValueError, match="no trajectory"):
        plots.plot_states(events_only)
    with pytest.raises(ValueError, match="no event log"):
        plots.plot_sampling_instants(summary_only)
    assert plots.plot_sampling_instants(events_only) is not None


def test_two_dimensional_states() -> None:
    from test_scenario import two_dimensional

    result = etsmc.simulate(two_dimensional())
    fig = plots.plot_states(result)
    assert len(fig.axes[0].get_lines()) == 2 * (result.n + 1)
