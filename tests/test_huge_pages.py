"""Large buffers on huge pages (README, "Performance", its "Large buffers on huge pages")
change how memory is backed, never a value: a swarm whose event log, trajectory and
summary columns are blocks of several MiB gives the same bytes with the advice (this
process) and without it (``ETSMC_HUGE_PAGES=0``, a child process)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import polars as pl
from polars.testing import assert_frame_equal

import etsmc
from etsmc import generators

#: 20,000 followers for 40 steps: about 0.8 M events, so each f64 column of the log is
#: about 6 MiB, above the 4 MiB from which blocks are advised.
N, STEPS, DT = 20_000, 40, 1e-3

CHILD = textwrap.dedent(
    """
    import sys
    import etsmc
    from etsmc import generators
    sc = generators.swarm({n}, dt={dt}, t_end={t_end}, seed=3, record="full")
    r = etsmc.simulate(sc, threads=2)
    out = sys.argv[1]
    r.events.write_ipc(out + "/events.arrow")
    r.trajectory.write_ipc(out + "/trajectory.arrow")
    r.summary().write_ipc(out + "/summary.arrow")
    """
)


def test_huge_pages_change_no_value(tmp_path: Path) -> None:
    sc = generators.swarm(N, dt=DT, t_end=STEPS * DT, seed=3, record="full")
    here = etsmc.simulate(sc, threads=2)
    assert here.events.height * 8 > 4 << 20, "the log's columns are advised blocks"
    script = CHILD.format(n=N, dt=DT, t_end=STEPS * DT)
    env = {**os.environ, "ETSMC_HUGE_PAGES": "0"}
    subprocess.run([sys.executable, "-c", script, str(tmp_path)], env=env, check=True, timeout=300)
    assert_frame_equal(here.events, pl.read_ipc(tmp_path / "events.arrow"), check_exact=True)
    assert_frame_equal(here.trajectory, pl.read_ipc(tmp_path / "trajectory.arrow"), check_exact=True)
    assert_frame_equal(here.summary(), pl.read_ipc(tmp_path / "summary.arrow"), check_exact=True)
