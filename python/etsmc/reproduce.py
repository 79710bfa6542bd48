"""Reproduce the paper's section V: every case, its figures, and the claims checked.

:func:`reproduce` runs each case of :func:`etsmc.presets.sinha2017`, writes four
figures per case and ``summary.md``: the per-follower summaries of every case and,
claim by claim, what the paper says against what we measure, with a verdict.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from pathlib import Path

import polars as pl

from etsmc import _report, analysis, plots, presets
from etsmc.errors import config_error
from etsmc.graph import GraphReport
from etsmc.result import Result, simulate

__all__ = ["FIGURES", "Claim", "reproduce"]

FIGURES: dict[str, str] = {
    "states": "states and the leader",
    "errors": "tracking errors",
    "inter_event": "inter-event time per follower",
    "sampling": "sampling instants of all followers",
}
"""The figures written per case: ``<case>_<kind>.png``."""

_PAPER_FIGURES = {
    "nominal": {"states": "fig. 2", "errors": "fig. 3", "inter_event": "figs. 4-7", "sampling": "fig. 8"},
    "matched": {"states": "fig. 9"},
    "mismatched": {"states": "fig. 10"},
    "formation": {"states": "fig. 11", "sampling": "fig. 12"},
    "formation_matched": {"states": "fig. 13", "sampling": "fig. 14"},
    "formation_mismatched": {"states": "fig. 15", "sampling": "fig. 16"},
}

HOLDS, PARTIAL, FAILS = "holds", "holds only partially", "does not hold"
_RANK = {HOLDS: 0, PARTIAL: 1, FAILS: 2}


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper's section V, what we measured and our verdict."""

    claim: str
    source: str
    measured: str
    verdict: str


def _nan_to_null(frame: pl.DataFrame) -> pl.DataFrame:
    return frame.with_columns(pl.col(pl.Float64).fill_nan(None))


def _max(frame: pl.DataFrame, col: str) -> float:
    value = frame[col].max()
    return math.nan if value is None else float(value)


def _slowest(summary: pl.DataFrame) -> str:
    never = summary.filter(pl.col("settling_time").is_null())["agent"].to_list()
    if never:
        return f"never (followers {never} do not settle)"
    return f"{_max(summary, 'settling_time'):.3g} s"


def _tracking(summary: pl.DataFrame, tol: float, t_end: float) -> tuple[str, str]:
    """Verdict and numbers for 'tracks the leader in finite time'.

    Holds when every follower is within ``tol`` for good before ``t_end / 2`` (a
    settling time at the very end of the run is no evidence of convergence);
    partially when the error stays in a band of ``10 tol`` over the second half.
    """
    settle = summary["settling_time"]
    final, tail = _max(summary, "final_error"), _max(summary, "rms_error_tail")
    text = (
        f"settling times to |e| <= {tol:g} per follower: {', '.join(_report.fmt(v, 3) for v in settle.to_list())} s; "
        f"max final |e| = {final:.3g}, max RMS error over the second half = {tail:.3g}"
    )
    early = settle.null_count() == 0 and float(settle.max()) <= t_end / 2
    if early and tail <= tol:
        return HOLDS, text
    if tail <= 10 * tol:
        return PARTIAL, text + f" (a band near the leader, not within {tol:g} for every follower)"
    return FAILS, text


@dataclasses.dataclass(frozen=True)
class _Measured:
    summaries: dict[str, pl.DataFrame]
    zeno: pl.DataFrame
    cancel: pl.DataFrame  # the nominal case under the law `cancel`
    halves: pl.DataFrame  # nominal: events per step in each half of the run
    dt: float
    t_end: float
    tol: float
    warnings: tuple[str, ...]
    # Located events (README, "Sampled or located events"): the first Zeno finding of
    # eq. (27) as printed, (follower, t_zeno); the summary with on_zeno = "regularize".
    zeno_hit: tuple[int, float] | None = None
    located: pl.DataFrame | None = None


def _halves(events: pl.DataFrame, steps: int, t_end: float) -> pl.DataFrame:
    late = pl.col("t") >= t_end / 2
    return (
        events.filter(pl.col("k") > 0)
        .group_by("agent")
        .agg((~late).sum().alias("first"), late.sum().alias("second"))
        .select("agent", (pl.col("first", "second") / (steps / 2)))
        .sort("agent")
    )


def _claims(m: _Measured) -> list[Claim]:
    summaries, zeno, dt, tol, t_end = m.summaries, m.zeno, m.dt, m.tol, m.t_end
    nominal = summaries["nominal"]
    claims = []

    verdict, text = _tracking(nominal, tol, t_end)
    cancel_tail = _max(m.cancel, "rms_error_tail")
    text += (
        f". Follower 2, whose row of H = L + B is that of the identity, settles to "
        f"{_report.fmt(nominal['final_error'][1], 3)}; the law as printed cancels the drift only where H = I. "
        f"With the law `cancel` (exact cancellation) the max RMS error over the second half is {cancel_tail:.3g}"
    )
    claims.append(Claim("Consensus tracking is achieved in finite time, and fast", "V-A, figs. 2-3", text, verdict))

    bound = zeno.filter(pl.col("step_bound"))["agent"].to_list()
    iet = ", ".join(f"{_report.fmt(v, 3)}" for v in zeno["iet_min"].to_list())
    iet_half = ", ".join(f"{_report.fmt(v, 3)}" for v in zeno["iet_min_half"].to_list())
    text = (
        f"min inter-event time per follower at dt = {dt:g}: {iet} s; at dt/2: {iet_half} s; "
        f"step-bound (halving dt halves the minimum): followers {bound or 'none'}. "
        "A step-bound minimum means the rule fires at consecutive solver steps: no positive "
        "lower bound on the inter-event time is observed"
    )
    verdict = HOLDS if not bound else (FAILS if len(bound) == zeno.height else PARTIAL)
    located_zeno = zeno.filter(pl.col("zeno_located").fill_null(False))["agent"].to_list()
    if m.zeno_hit is not None:
        agent, t_zeno = m.zeno_hit
        text += (
            f". In continuous time (located events) the rule is Zeno: follower {agent} first, "
            f"its events accumulating at t = {_report.fmt(t_zeno, 3)} s; Zeno followers: {located_zeno or 'none'}"
        )
        verdict = FAILS if len(located_zeno) == zeno.height else PARTIAL
    elif "zeno_located" in zeno.columns and zeno["zeno_located"].is_not_null().all():
        text += ". In continuous time (located events) no follower is Zeno"
    claims.append(Claim("No Zeno behaviour", "V-A, figs. 4-7; section VI", text, verdict))

    rows = []
    worst = 0.0
    for case in ("nominal", "formation"):
        if case in summaries:
            eps = summaries[case]["events_per_step"]
            worst = max(worst, float(eps.max()))
            rows.append(f"{case}: events per step {', '.join(_report.fmt(v, 3) for v in eps.to_list())}")
    text = "; ".join(rows) + " (1 = an update at every solver step, i.e. continuous control)"
    if m.located is not None:
        loc = m.located
        text += (
            f"; located, with on_zeno = \"regularize\" (dwell dt after a Zeno finding): events per dt "
            f"{', '.join(_report.fmt(v, 3) for v in loc['events_per_step'].to_list())}, median inter-event time "
            f"{', '.join(_report.fmt(v, 3) for v in loc['iet_median'].to_list())} s"
        )
        worst = max(worst, float(loc["events_per_step"].max()))
    verdict = HOLDS if worst <= 0.1 else PARTIAL if worst <= 0.5 else FAILS
    claims.append(Claim("Controller updates are minimal (less computation)", "V-A; V-C, fig. 12", text, verdict))

    if "matched" in summaries:
        _, text = _tracking(summaries["matched"], tol, t_end)
        ratio = _max(summaries["matched"], "rms_error_tail") / max(_max(nominal, "rms_error_tail"), 1e-300)
        text += (
            f"; its RMS error over the second half is {ratio:.3g} times the nominal case's "
            "(judged against the nominal case: rejection means no error beyond the nominal one)"
        )
        verdict = HOLDS if ratio <= 1.5 else PARTIAL if ratio <= 10 else FAILS
        claims.append(Claim("A matched disturbance (0.3) is rejected completely", "V-B, fig. 9", text, verdict))

    if "mismatched" in summaries:
        verdict, text = _tracking(summaries["mismatched"], tol, t_end)
        text += f"; slowest settling {_slowest(summaries['mismatched'])} against {_slowest(nominal)} without disturbance"
        t_dist, t_nom = _max(summaries["mismatched"], "settling_time"), _max(nominal, "settling_time")
        if verdict == HOLDS and not t_dist <= 2 * t_nom:
            verdict = PARTIAL
        claims.append(
            Claim(
                "A large disturbance (amplitude 9) is still tracked in finite time, not much slower",
                "V-B, fig. 10",
                text,
                verdict,
            )
        )

    formation = [c for c in ("formation", "formation_matched", "formation_mismatched") if c in summaries]
    if formation:
        results = {c: _tracking(summaries[c], tol, t_end) for c in formation}
        text = "; ".join(f"{c}: {t}" for c, (_, t) in results.items())
        verdict = max((v for v, _ in results.values()), key=_RANK.__getitem__)
        claims.append(Claim("Formation is achieved in finite time, also under disturbance", "V-C, figs. 11, 13, 15", text, verdict))

    first, second = m.halves["first"].to_list(), m.halves["second"].to_list()
    text = (
        f"nominal, events per step in the first half of the run: {', '.join(_report.fmt(v, 3) for v in first)}; "
        f"in the second half: {', '.join(_report.fmt(v, 3) for v in second)}"
    )
    more = sum(s > f for f, s in zip(first, second, strict=True))
    verdict = HOLDS if more == len(first) else PARTIAL if more else FAILS
    claims.append(Claim("Sampling increases once the sliding mode is enforced", "V-A, fig. 8", text, verdict))

    beta = [w for w in m.warnings if "beta" in w]
    claims.append(
        Claim(
            "The trigger's beta lies in (0, lambda_2(L))",
            "eq. (27), parameter table",
            "graph check: " + (beta[0] if beta else "no warning"),
            FAILS if beta else HOLDS,
        )
    )
    return claims


def reproduce(
    out: str | os.PathLike[str],
    *,
    dt: float = 1e-4,
    t_end: float = 10.0,
    cases: tuple[str, ...] = presets.CASES,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Runs the paper's example, writes the figures and ``summary.md`` into ``out``.

    Parameters
    ----------
    out : path
        Directory (created if needed).
    dt, t_end : float
        Step and final time of every run.
    cases : tuple of str
        Which cases of :data:`etsmc.presets.CASES` to run.
    progress : callable, optional
        Called with a short message before each run.

    Returns
    -------
    pathlib.Path
        The written ``summary.md``.

    Examples
    --------
    >>> import tempfile
    >>> path = reproduce(tempfile.mkdtemp(), dt=1e-3, t_end=1.0, cases=("nominal",))
    >>> sorted(p.name for p in path.parent.iterdir())[:2]
    ['nominal_errors.png', 'nominal_inter_event.png']
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _msg: None)
    if "nominal" not in cases:
        raise config_error("cases", "cases: the claims are measured against 'nominal'; include it")
    summaries: dict[str, pl.DataFrame] = {}
    paper = presets.sinha2017(dt=dt, t_end=t_end)
    report = paper.check()
    halves = None
    for case in cases:
        say(f"running {case} (dt = {dt:g}, t_end = {t_end:g})")
        result = simulate(presets.sinha2017(case, dt=dt, t_end=t_end))
        summaries[case] = _nan_to_null(result.summary())
        if case == "nominal":
            halves = _halves(result.events, result.steps, t_end)
            nominal_result = result
        _figures(result, case, out)
    say("running nominal with the law `cancel`")
    cancel = simulate(paper.with_overrides(controller__law="cancel"), record="summary").summary()
    say(f"Zeno diagnosis: nominal at dt = {dt:g} and {dt / 2:g}, and located")
    zeno = analysis.zeno_diagnosis(paper)
    say("running nominal with located events (on_zeno = stop, then regularize)")
    stopped = simulate(paper.with_overrides(events="located", on_zeno="stop", method="rk4"), record="summary")
    hit = None if stopped.zeno is None else (stopped.zeno[0], stopped.zeno[2])
    located = simulate(paper.with_overrides(events="located", on_zeno="regularize", method="rk4"), record="events")
    _inter_event_figure(nominal_result, located, out / "nominal_inter_event_located.png")
    measured = _Measured(
        summaries, zeno, _nan_to_null(cancel), halves, dt, t_end, paper.settle_tol, report.warnings,
        zeno_hit=hit, located=_nan_to_null(located.summary()),
    )  # fmt: skip
    path = out / "summary.md"
    path.write_text(_markdown(measured, _claims(measured), report), encoding="utf-8")
    return path


def _inter_event_figure(sampled: Result, located: Result, path: Path) -> None:
    """Inter-event times against t per follower, sampled (left) beside located with
    ``on_zeno = "regularize"`` (right)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 2.0 * sampled.n), layout="constrained")
    axes = fig.subplots(sampled.n, 2, sharex=True, squeeze=False)
    plots.plot_inter_event(sampled, ax=list(axes[:, 0]))
    plots.plot_inter_event(located, ax=list(axes[:, 1]))
    axes[0, 0].set_title("sampled (triggers at the grid points)")
    axes[0, 1].set_title("located (regularized after a Zeno finding)")
    fig.savefig(path, dpi=110)
    fig.clear()


def _figures(result: Result, case: str, out: Path) -> None:
    draw = {
        "states": plots.plot_states,
        "errors": plots.plot_errors,
        "inter_event": plots.plot_inter_event,
        "sampling": plots.plot_sampling_instants,
    }
    for kind, plot in draw.items():
        fig = plot(result, path=out / f"{case}_{kind}.png")
        fig.clear()


def _markdown(m: _Measured, claims: list[Claim], report: GraphReport) -> str:
    summaries, zeno, dt, t_end, tol = m.summaries, m.zeno, m.dt, m.t_end, m.tol
    table = pl.concat([s.select(pl.lit(c).alias("case"), pl.all()) for c, s in summaries.items()])
    lines = [
        "# Sinha & Mishra (2017), section V, reproduced with etsmc",
        "",
        f"Every case of the paper's example (preset `sinha2017`): law `paper` (eq. 13 as printed), "
        f"trigger eq. (27) on the tracking error, RK4 with held controls, dt = {dt:g}, t_end = {t_end:g}; "
        f"settling tolerance {tol:g}.",
        "",
        "## Graph check",
        "",
        "```",
        str(report),
        "```",
        "",
        "The paper requires beta in (0, lambda_2(L)); its own example has eig(L) = {0, 1, 1, 1}, "
        "so lambda_2 = 1 and its beta = 1 violates the condition (the check's warning above).",
        "",
        "## Per-follower summaries",
        "",
        _report.markdown_table(table),
        "",
        "## Zeno diagnosis (nominal case, dt and dt/2)",
        "",
        _report.markdown_table(zeno),
        "",
        "## The paper's claims against what we measure",
        "",
    ]
    for k, c in enumerate(claims, start=1):
        lines += [f"{k}. **{c.claim}** ({c.source}). Measured: {c.measured}. Verdict: **{c.verdict}**.", ""]
    lines += [
        "How the verdicts are decided: tracking *holds* when every follower is within the tolerance for good "
        "before t_end/2 and the RMS error over the second half is within it, *holds only partially* when that "
        "RMS error is within 10 times the tolerance; 'no Zeno' fails for the followers whose minimum "
        "inter-event time is step bound; updates are 'minimal' up to 0.1 events per step (partially up to 0.5); "
        "a disturbance is 'rejected' when the RMS error over the second half is at most 1.5 times the nominal "
        "one (partially up to 10 times).",
        "",
        "## Figures",
        "",
        "| file | shows | paper |",
        "|---|---|---|",
    ]
    for case in summaries:
        for kind, what in FIGURES.items():
            paper = _PAPER_FIGURES.get(case, {}).get(kind, "-")
            lines.append(f"| `{case}_{kind}.png` | {case}: {what} | {paper} |")
    lines.append(
        "| `nominal_inter_event_located.png` | nominal: inter-event times, sampled beside located "
        "(regularized after a Zeno finding) | figs. 4-7 |"
    )
    return "\n".join(lines) + "\n"
