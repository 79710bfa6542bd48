"""The memory budget bounds what a run adds to the process, its frames and summary
included: the growth of the peak resident set (``ru_maxrss``) over a warmed-up
interpreter stays within the estimate the budget is checked against, with 10 % slack.

Each case runs in a fresh interpreter (the peak is a high-water mark) with its budget set
to exactly its estimate, so it is accepted and must keep to it.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

CHILD = textwrap.dedent(
    """
    import json, resource, sys
    import etsmc
    from etsmc import generators, presets, Trigger

    def peak():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    warm = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=0.5), memory_budget=None)
    _ = warm.trajectory, warm.events, warm.summary()  # polars and numpy warmed up
    case = sys.argv[1]
    if case == "full":  # every follower fires at every step: the event log at its bound
        s = presets.sinha2017(dt=1e-5, t_end=4.0).with_overrides(trigger=Trigger.periodic(1e-5))
    elif case == "events":
        s = presets.sinha2017(dt=1e-5, t_end=4.0).with_overrides(record="events")
    else:  # a swarm's working state
        s = generators.swarm(200_000, t_end=0.02, dt=1e-3, seed=1, record="summary")
    estimate = etsmc._etsmc.estimate(s._spec)["total_bytes"]
    base = peak()
    r = etsmc.simulate(s, memory_budget=estimate)
    _ = r.trajectory, r.events, r.summary()
    print(json.dumps({"estimate": estimate, "growth": peak() - base}))
    """
)


@pytest.mark.parametrize("case", ["full", "events", "summary"])
def test_a_run_keeps_within_its_budget(case: str) -> None:
    proc = subprocess.run([sys.executable, "-c", CHILD, case], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout)
    assert out["estimate"] > 10 * 2**20  # large enough to measure
    assert out["growth"] <= 1.1 * out["estimate"], out
