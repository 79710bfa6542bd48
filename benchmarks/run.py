"""Speed and scale of etsmc against the baselines of ``baselines.py``, as JSON.

    python benchmarks/run.py [--quick] [--only NAME ...] [--out FILE]

Each comparison runs in this one process (the memory one in a subprocess of its own,
the hard-coded Rust one through cargo), so its ratios compare runs on the same machine
at the same time. Names:

- ``paper``: the paper's example (law ``paper``, sinha2017 on e_i), T = 10, dt = 1e-4,
  full recording: etsmc against (a) the NumPy per-step loop, (c) the hard-coded
  Rust example ``paper_hardcoded`` (no expressions, no recording) and (g) a numba loop
  of the hand-written example recording the same rows; the trajectories of etsmc and
  (a), and of etsmc and (g), are compared point by point.
- ``swarm``: N = 10^5 followers, 300 steps of dt = 1e-3, law ``local``, sinha2017 on
  the sigma gap, summary only: etsmc agent-steps per second at 1 and 2 threads against
  (b) the vectorized NumPy + scipy.sparse version, (d) the hard-coded Rust example
  ``swarm_hardcoded`` (the same swarm written by hand: followers of a kind in blocks through etsmc's
  block kernels, the RK4 stages and the tick in one pass, rayon) and (e)
  the same math as numba ``prange`` loops; final states and event counts compared.
  Then the same swarm for 200 steps keeping the event log (``record = "events"``, the
  frame built) against its summary run.
- ``memory``: N = 10^6 (100 steps, summary only) in a subprocess: peak resident memory
  (``VmHWM``; ``ru_maxrss`` too) against the state, graph and requested output of the run.
  Runs first: a child's ``ru_maxrss`` starts at its parent's peak.
- ``located``: located events against SciPy's solve_ivp with events, and the paper's
  example located against sampled (``located.py``).
- ``sweep``: 2,000 runs of the paper's example over K in [5, 30] at dt = 1e-3 (T = 10):
  runs per second at 1 and 2 threads, through a dask LocalCluster (2 worker processes)
  of (f), a numba ``prange`` ensemble of the hand-written example, and of (h), the
  hard-coded Rust example ``sweep_hardcoded`` (the runs as lanes of blocks by hand,
  etsmc's block kernels, rayon); each run's events and final error compared with (f),
  and bit for bit with (h).

``--quick`` shrinks every size for a smoke run. Progress and the headline ratios go to
stderr, the JSON to stdout (and ``--out``). Needs ``pip install ".[bench]"`` (scipy,
dask, numba; the numba baselines are skipped with a note without numba).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import baselines  # noqa: E402
from located import bench_located  # noqa: E402

try:
    import baselines_numba  # noqa: E402
except ImportError as missing:  # numba is in the bench extra only
    baselines_numba = None
    NUMBA_MISSING = f"numba not importable ({missing}): the numba baselines were skipped"

import etsmc  # noqa: E402
from etsmc import _toml, generators, presets  # noqa: E402

NAMES = ("memory", "paper", "swarm", "sweep", "list", "located")  # memory first: see bench_memory


def log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def ratio(name: str, value: float | None, what: str) -> float | None:
    """Logs a headline ratio to stderr and returns it."""
    if value is not None:
        log(f"{name}: {value:.2f}x ({what})")
    return value


def threading_layer() -> str | None:
    """The threading layer numba's parallel loops ran on (``omp``, ``tbb``, ``workqueue``)."""
    import numba

    try:
        return str(numba.threading_layer())
    except ValueError:  # no parallel function has run yet
        return None


def numba_skipped() -> dict[str, Any]:
    return {"seconds": None, "note": NUMBA_MISSING}


def best_of(repeat: int, fn: Any) -> tuple[float, Any]:
    """The shortest of ``repeat`` wall-clock timings of ``fn()``, and its last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def fill_seconds(nbytes: int) -> float:
    """The wall time of writing ``nbytes`` of freshly allocated memory once, half on each
    of two threads (numpy releases the interpreter while it fills); the memory is freed
    after the clock stopped, as the runs' results are."""
    n = max(nbytes // 16, 1)
    with ThreadPoolExecutor(2) as pool:
        start = time.perf_counter()
        filled = [part.result() for part in [pool.submit(np.full, n, 1.0) for _ in range(2)]]
        seconds = time.perf_counter() - start
    del filled
    return seconds


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for name in ("numpy", "scipy", "polars", "dask", "distributed"):
        try:
            versions[name] = __import__(name).__version__
        except ImportError:
            versions[name] = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_bytes": os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "etsmc": etsmc.__version__,
        **versions,
    }


# -- paper ----------------------------------------------------------------------------


@functools.cache
def build_example(name: str) -> tuple[Path | None, str]:
    """Builds a hard-coded Rust example with cargo: its path, or None and why not."""
    cargo = shutil.which("cargo")
    if cargo is None:
        return None, f"cargo not found: the hard-coded Rust example {name} was skipped"
    cmd = [cargo, "build", "--release", "-p", "etsmc-core", "--features", "sim", "--example", name]
    log("building the hard-coded Rust example: " + " ".join(cmd[1:]))
    built = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    exe = ROOT / "target" / "release" / "examples" / name
    if built.returncode != 0 or not exe.exists():
        return None, f"cargo build failed: {built.stderr.strip()[-500:]}"
    return exe, ""


def hardcoded_rust(t_end: float, dt: float, repeat: int) -> dict[str, Any]:
    """(c): build and run the hard-coded example; None-valued with a note without cargo."""
    exe, why = build_example("paper_hardcoded")
    if exe is None:
        return {"seconds": None, "note": why}
    runs = []
    for _ in range(repeat):
        out = subprocess.run([exe, repr(t_end), repr(dt)], capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout))
    best = min(runs, key=lambda r: r["seconds"])
    return {**best, "note": "seconds timed inside the program (no process start); no recording"}


def write_swarm(scenario: etsmc.Scenario, folder: Path) -> None:
    """The swarm's graph, pinning and initial states as the files (d) reads."""
    edges = scenario.graph.edges
    np.asarray(edges.i, dtype="<u4").tofile(folder / "i.u32")
    np.asarray(edges.j, dtype="<u4").tofile(folder / "j.u32")
    np.asarray(edges.w, dtype="<f8").tofile(folder / "w.f64")
    np.asarray(scenario.graph.pinning, dtype="<f8").tofile(folder / "pinning.f64")
    np.asarray(scenario.followers.x0, dtype="<f8").reshape(-1).tofile(folder / "x0.f64")


def hardcoded_swarm(folder: Path, steps: int, dt: float, threads: int) -> dict[str, Any]:
    """(d): the hard-coded Rust swarm on the files of ``write_swarm`` in ``folder``; its
    final states and event counts are returned as arrays for the agreement check."""
    exe, why = build_example("swarm_hardcoded")
    if exe is None:
        return {"seconds": None, "note": why}
    cmd = [str(exe), str(folder), str(steps), repr(dt), str(threads)]
    out = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    out["x"] = np.fromfile(folder / "x_final.f64", dtype="<f8")
    out["events_per_follower"] = np.fromfile(folder / "events.u64", dtype="<u8")
    return out


def numba_paper(t_end: float, dt: float, result: etsmc.Result) -> dict[str, Any]:
    """(g): the numba loop of the hand-written example with its recording, best of 5
    (compiled before the clock starts), and its agreement with etsmc's ``result``."""
    if baselines_numba is None:
        return numba_skipped()
    baselines_numba.paper_numba(10 * dt, dt)  # compiles
    seconds, g = best_of(5, lambda: baselines_numba.paper_numba(t_end, dt))
    traj = result.trajectory
    diff = {}
    for name in ("x", "e", "sigma", "u"):
        ours = traj[name].fill_null(np.nan).to_numpy()
        diff[f"max_abs_diff_{name}"] = float(np.nanmax(np.abs(ours - g["trajectory"][name])))
    per_follower = np.bincount(g["events"][:, 0].astype(np.int64), minlength=5)[1:]
    events = result.summary()["events"].to_numpy()
    return {
        "seconds": seconds,
        "trajectory_rows": int(g["trajectory"]["t"].size),
        "event_rows": int(g["events"].shape[0]),
        "agreement_with_etsmc": {
            **diff,
            "same_grid_and_agents": bool(
                np.array_equal(traj["t"].to_numpy(), g["trajectory"]["t"])
                and np.array_equal(traj["agent"].to_numpy(), g["trajectory"]["agent"])
            ),
            "events_etsmc": events.tolist(),
            "events_numba_g": per_follower.tolist(),
            "events_relative_difference": float(abs(int(per_follower.sum()) - int(events.sum())) / events.sum()),
        },
        "note": "best of 5, compiled first; writes etsmc's trajectory rows (long form) and event-log rows "
        "into preallocated numpy arrays",
    }


def bench_paper(quick: bool) -> dict[str, Any]:
    t_end, dt = (2.0, 1e-4) if quick else (10.0, 1e-4)
    scenario = presets.sinha2017(dt=dt, t_end=t_end)
    log(f"paper: etsmc, T = {t_end}, dt = {dt}, full recording")

    def run_etsmc() -> etsmc.Result:
        result = etsmc.simulate(scenario)
        _ = result.trajectory, result.events  # the frames, built zero-copy
        return result

    t_etsmc, result = best_of(5, run_etsmc)
    from etsmc import _etsmc

    spec = scenario._spec  # read and checked when the scenario was made
    t_raw, _ = best_of(5, lambda: _etsmc.simulate(spec))
    log("paper: (a) the NumPy per-step loop")
    t_numpy, ref = best_of(1 if not quick else 2, lambda: baselines.paper_numpy(t_end, dt))
    log("paper: (c) the hard-coded Rust example")
    hard = hardcoded_rust(t_end, dt, repeat=5)
    log("paper: (g) the numba loop of the hand-written example, recording the same rows")
    g = numba_paper(t_end, dt, result)
    traj = result.trajectory.sort("t", "agent")
    x = traj["x"].to_numpy().reshape(-1, 5)
    follower_rows = traj.filter(traj["agent"] > 0)
    u = follower_rows["u"].to_numpy().reshape(-1, 4)
    e = follower_rows["e"].to_numpy().reshape(-1, 4)
    events = result.summary()["events"].to_list()
    out: dict[str, Any] = {
        "t_end": t_end,
        "dt": dt,
        "steps": result.steps,
        "trajectory_rows": traj.height,
        "etsmc_seconds": t_etsmc,
        "etsmc_raw_seconds": t_raw,
        "numpy_a_seconds": t_numpy,
        "hardcoded_c": hard,
        "ratio_numpy_a_over_etsmc": t_numpy / t_etsmc,
        "ratio_etsmc_over_hardcoded_c": None if hard["seconds"] is None else t_etsmc / hard["seconds"],
        "numba_g": g,
        "ratio_numba_g_over_etsmc": ratio(
            "paper: numba (g) time / etsmc time", None if g["seconds"] is None else g["seconds"] / t_etsmc,
            "goal >= 1.0",
        ),
        "agreement_with_a": {
            "max_abs_diff_x": float(np.abs(x - ref["x"]).max()),
            "max_abs_diff_e": float(np.abs(e - ref["e"]).max()),
            "max_abs_diff_u": float(np.abs(u - ref["u"]).max()),
            "events_etsmc": events,
            "events_numpy_a": ref["events"].tolist(),
        },
        "notes": "etsmc_seconds: etsmc.simulate(scenario) with the trajectory and events frames built, "
        "best of 5; etsmc_raw_seconds: the compiled call alone; numpy_a: one run",
    }
    if hard["seconds"] is not None:
        out["agreement_with_c"] = {
            "max_abs_diff_x_final": float(np.abs(np.array(hard["x_final"]) - x[-1]).max()),
            "events_etsmc_total": int(sum(events)),
            "events_c_total": hard["events"],
        }
    return out


# -- swarm ----------------------------------------------------------------------------


def bench_swarm(quick: bool) -> dict[str, Any]:
    n, steps, dt = (10_000, 100, 1e-3) if quick else (100_000, 300, 1e-3)
    log(f"swarm: building N = {n}")
    # Requested output: the summary (record = "summary", O(N)); baseline (b) records nothing.
    t_build, scenario = best_of(1, lambda: generators.swarm(n, dt=dt, t_end=steps * dt, seed=0))
    from etsmc import _etsmc

    t_desc, _ = best_of(1, lambda: _etsmc.Spec(scenario.to_dict()))  # read and checked again
    one_step = dataclasses.replace(scenario, t_end=dt)
    t_setup, _ = best_of(1, lambda: etsmc.simulate(one_step, threads=1))
    # etsmc and (d) alternate, best of three each: the speed of this shared machine drifts
    # by 20 % and more within minutes, and a ratio should compare runs made side by side.
    runs: dict[int, tuple[float, Any]] = {}
    hard: dict[int, dict[str, Any]] = {}
    build_example("swarm_hardcoded")  # before the timed rounds
    files = tempfile.TemporaryDirectory()
    write_swarm(scenario, Path(files.name))
    edges = np.array(scenario.graph.edges, dtype=float)
    pinning = np.array(scenario.graph.pinning)
    x0 = np.array([f.x0[0] for f in scenario.followers])
    numba_e: tuple[float, Any] | None = None
    if baselines_numba is not None:
        log("swarm: compiling (e), the numba prange loops")
        baselines_numba.swarm_numba(edges, pinning, x0, steps=1, dt=dt)
    for rep in range(3):
        if baselines_numba is not None:
            log(f"swarm: (e) numba prange, {steps} steps (round {rep + 1} of 3)")
            run_e = best_of(1, lambda: baselines_numba.swarm_numba(edges, pinning, x0, steps=steps, dt=dt))
            numba_e = run_e if numba_e is None else min(numba_e, run_e, key=lambda r: r[0])
        for threads in (1, 2):
            log(f"swarm: etsmc, {steps} steps, threads = {threads} (round {rep + 1} of 3)")
            run = best_of(1, lambda threads=threads: etsmc.simulate(scenario, threads=threads).summary())
            runs[threads] = min(runs.get(threads, run), run, key=lambda r: r[0])
            log(f"swarm: (d) the hard-coded Rust swarm, threads = {threads}")
            h = hardcoded_swarm(Path(files.name), steps, dt, threads)
            best = hard.get(threads, {}).get("seconds")
            if threads not in hard or (h["seconds"] is not None and (best is None or h["seconds"] < best)):
                hard[threads] = h
    files.cleanup()
    log("swarm: (b) NumPy + scipy.sparse")
    t_numpy, ref = best_of(1, lambda: baselines.swarm_numpy(edges, pinning, x0, steps=steps, dt=dt))
    summary = runs[2][1]
    ref_error = np.abs(ref["x"] - ref["x_leader"][0])  # |e_i(t_end)|, alpha = 0
    ev = summary["events"].to_numpy()
    # The same check over the first steps, before rounding differences grow.
    short = min(steps, 50)
    early = etsmc.simulate(dataclasses.replace(scenario, t_end=short * dt)).summary()
    early_ref = baselines.swarm_numpy(edges, pinning, x0, steps=short, dt=dt)
    agent_steps = n * steps
    t1, t2 = runs[1][0], runs[2][0]
    if hard[2].get("seconds") is None:
        hardcoded: dict[str, Any] = {"note": hard[2]["note"]}
    else:
        ev_d = hard[2]["events_per_follower"]
        error_d = np.abs(hard[2]["x"] - hard[2]["x_leader"])  # |e_i(t_end)|, alpha = 0
        stepping_2 = max(t2 - t_setup, 1e-12)
        hardcoded = {
            "agent_steps_per_second_threads_1": hard[1]["agent_steps_per_second"],
            "agent_steps_per_second_threads_2": hard[2]["agent_steps_per_second"],
            "speedup_threads_1_to_2": hard[1]["seconds"] / hard[2]["seconds"],
            "ratio_hardcoded_d_threads_2_over_numpy_b": t_numpy / hard[2]["seconds"],
            "ratio_etsmc_stepping_threads_2_over_hardcoded_d_threads_2": hard[2]["seconds"] / stepping_2,
            "agreement_with_etsmc": {
                "max_abs_diff_final_error": float(np.abs(summary["final_error"].to_numpy() - error_d).max()),
                "events_d": int(ev_d.sum()),
                "followers_with_other_event_count": int((ev != ev_d).sum()),
            },
            "note": "seconds timed inside the program (the stepping alone: no process start, no file reading, "
            "no summary), against etsmc's stepping (end to end minus the one-step setup); etsmc's "
            "elementary functions on blocks of 64 followers of a kind, with etsmc's arithmetic operation for operation",
        }
    numba = numba_swarm(numba_e, summary, ref, steps, t2, t_numpy)
    events_log = swarm_event_log(scenario, 100 if quick else 200, dt)
    return {
        "n": n,
        "edges": len(scenario.graph.edges),
        "steps": steps,
        "dt": dt,
        "numba_e": numba,
        "event_log": events_log,
        "build_scenario_seconds": t_build,
        "scenario_desc_seconds": t_desc,
        "etsmc_setup_seconds_one_step": t_setup,
        "etsmc_seconds_threads_1": t1,
        "etsmc_seconds_threads_2": t2,
        "numpy_b_seconds": t_numpy,
        "agent_steps_per_second": {"etsmc_threads_1": agent_steps / t1, "etsmc_threads_2": agent_steps / t2,
                                   "numpy_b": agent_steps / t_numpy},  # fmt: skip
        "agent_steps_per_second_stepping_only": {
            "etsmc_threads_1": agent_steps / max(t1 - t_setup, 1e-12),
            "etsmc_threads_2": agent_steps / max(t2 - t_setup, 1e-12),
        },
        "ratio_etsmc_threads_2_over_numpy_b": ratio("swarm: etsmc (2 threads) over NumPy (b)", t_numpy / t2, "goal >= 10"),
        "speedup_threads_1_to_2": t1 / t2,
        "identical_summary_threads_1_and_2": bool(runs[1][1].equals(summary)),
        "hardcoded_d": hardcoded,
        "agreement_with_b": {
            "max_abs_diff_final_error": float(np.abs(summary["final_error"].to_numpy() - ref_error).max()),
            "mean_final_error_etsmc": float(summary["final_error"].mean()),
            "mean_final_error_numpy_b": float(ref_error.mean()),
            "events_etsmc": int(ev.sum()),
            "events_numpy_b": int(ref["events"].sum()),
            "followers_with_other_event_count": int((ev != ref["events"]).sum()),
            f"first_{short}_steps_max_abs_diff_final_error": float(
                np.abs(early["final_error"].to_numpy() - np.abs(early_ref["x"] - early_ref["x_leader"][0])).max()
            ),
            f"first_{short}_steps_followers_with_other_event_count": int(
                (early["events"].to_numpy() != early_ref["events"]).sum()
            ),
        },
        "notes": "etsmc and (d): best of three, alternating; etsmc seconds: "
        "etsmc.simulate(scenario, threads=k).summary() end to end (Scenario._desc, "
        "conversion, graph and expression build, stepping, summary); setup: the same for one step. "
        "(b) evaluates sin, cos, exp with NumPy's own loops, which round differently from etsmc's kernels "
        "in the last bit; the closed loop amplifies that",
    }


def numba_swarm(
    run_e: tuple[float, Any] | None, summary: Any, ref: dict[str, np.ndarray], steps: int, t2: float, t_numpy: float
) -> dict[str, Any]:
    """(e) against etsmc (2 threads) and (b): times and agreement."""
    if run_e is None:
        return numba_skipped()
    seconds, e = run_e
    ev = summary["events"].to_numpy()
    error_e = np.abs(e["x"] - e["x_leader"][0])  # |e_i(t_end)|, alpha = 0
    return {
        "seconds": seconds,
        "agent_steps_per_second": summary.height * steps / seconds,
        "ratio_etsmc_threads_2_over_numba_e": ratio("swarm: etsmc (2 threads) over numba (e)", seconds / t2, "goal >= 3"),
        "ratio_numba_e_over_numpy_b": t_numpy / seconds,
        "agreement_with_etsmc": {
            "max_abs_diff_final_error": float(np.abs(summary["final_error"].to_numpy() - error_e).max()),
            "events_etsmc": int(ev.sum()),
            "events_numba_e": int(e["events"].sum()),
            "events_relative_difference": float(abs(int(e["events"].sum()) - int(ev.sum())) / ev.sum()),
            "followers_with_other_event_count": int((ev != e["events"]).sum()),
        },
        "agreement_with_b": {
            "max_abs_diff_x": float(np.abs(e["x"] - ref["x"]).max()),
            "followers_with_other_event_count": int((e["events"] != ref["events"]).sum()),
        },
        "threading_layer": threading_layer(),
        "note": "best of three, alternating with etsmc and (d); compiled first; numba's own threads "
        "(NUMBA_NUM_THREADS, all cores); the time-only terms once per stage",
    }


def swarm_event_log(scenario: etsmc.Scenario, steps: int, dt: float) -> dict[str, Any]:
    """The swarm for ``steps`` steps keeping the event log (its frame built) against the
    same run with the summary only, 2 threads, alternating, best of three each."""
    summary_only = dataclasses.replace(scenario, t_end=steps * dt)
    with_log = summary_only.with_overrides(record="events")

    def logged() -> etsmc.Result:
        result = etsmc.simulate(with_log, threads=2)
        _ = result.events, result.summary()  # the frames
        return result

    def summarized() -> etsmc.Result:
        result = etsmc.simulate(summary_only, threads=2)
        result.summary()
        return result

    t_summary = t_events = t_fill = float("inf")
    rows = 0
    # The log's bytes once it is known (the run's columns: agent, k, step, iet_steps u32;
    # s, g, u f64; reason u8: 41 bytes; then t and iet f64, computed from step when the
    # result is made: 57 in all).
    log_bytes = 0
    for rep in range(3):
        log(f"swarm: {steps} steps, summary only against the event log, 2 threads (round {rep + 1} of 3)")
        # Each result is freed after its clock stopped (unmapping the log's 1.3 GB takes a while).
        seconds, result = best_of(1, summarized)
        t_summary = min(t_summary, seconds)
        del result
        seconds, result = best_of(1, logged)
        t_events = min(t_events, seconds)
        rows = result.events.height
        log_bytes = rows * 57
        del result
        # The floor: the log's bytes written into fresh pages at the same point of a round
        # (after a summary run, as the log's run comes), on both cores (a lower bound: the
        # run writes most of them from one thread while the other steps). On a virtual machine whose host takes back freed memory within seconds
        # (this one: benchmarks/README.md, "Fresh memory on this machine"), pages freed
        # long enough ago cost a host fault at their first touch.
        _, result = best_of(1, summarized)
        del result
        t_fill = min(t_fill, fill_seconds(log_bytes))
    # The same bytes written right after they were freed (pages the host still backs).
    t_recycled = min(fill_seconds(log_bytes) for _ in range(3))
    return {
        "steps": steps,
        "events": rows,
        "log_bytes": log_bytes,
        "write_log_bytes_seconds": t_fill,
        "write_log_bytes_recycled_seconds": t_recycled,
        "ratio_floor_summary_plus_writing_the_log": (t_summary + t_fill) / t_summary,
        "ratio_floor_recycled_pages": (t_summary + t_recycled) / t_summary,
        "summary_seconds": t_summary,
        "events_seconds": t_events,
        "events_per_second": rows / t_events,
        "ratio_events_over_summary": ratio(
            "swarm: time with the event log / summary only", t_events / t_summary, "goal <= 1.3"
        ),
        "note": "etsmc.simulate(scenario, threads=2) with record = 'events', then the events frame and "
        "the summary, against record = 'summary' and the summary; best of three each, alternating; "
        "each result freed after its clock stopped; write_log_bytes_seconds: numpy filling as many fresh "
        "bytes as the log's columns hold on both cores, after a summary run as the log's run comes, best of "
        "three (a lower bound of the log's cost here: the run writes most of its bytes from one thread); "
        "write_log_bytes_recycled_seconds: the same right after freeing them (pages the host still backs), "
        "best of three",
    }


# -- memory ---------------------------------------------------------------------------

_MEMORY_CHILD = textwrap.dedent(
    """
    import json, resource, sys, time
    def rss(field):
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    n, steps, dt = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    import etsmc
    from etsmc import _etsmc, generators
    out = {"rss_after_import": rss("VmRSS")}
    t = time.perf_counter()
    s = generators.swarm(n, dt=dt, t_end=steps * dt, record="summary")
    out["build_seconds"] = time.perf_counter() - t
    out["rss_after_scenario"] = rss("VmRSS")
    # The scenario was read, checked and built in Rust when it was made (in
    # build_seconds); converting it again here would only raise this child's peak.
    out["desc_seconds"] = 0.0
    out["rss_after_desc"] = out["rss_after_scenario"]
    out["estimate"] = dict(_etsmc.estimate(s._spec))
    out["rss_before_run"] = rss("VmRSS")
    out["hwm_before_run"] = rss("VmHWM")
    t = time.perf_counter()
    result = etsmc.simulate(s, memory_budget=None)
    out["simulate_seconds"] = time.perf_counter() - t
    summary = result.summary()
    out["summary_rows"] = summary.height
    out["summary_bytes"] = int(summary.estimated_size())
    out["edges"] = len(s.graph.edges)
    out["hwm_after_run"] = rss("VmHWM")
    out["ru_maxrss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    out["hwm_bytes"] = rss("VmHWM")
    print(json.dumps(out))
    """
)


def bench_memory(quick: bool) -> dict[str, Any]:
    n, steps, dt = (100_000, 10, 1e-3) if quick else (1_000_000, 100, 1e-3)
    log(f"memory: N = {n}, {steps} steps, summary only, in a subprocess")
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _MEMORY_CHILD, str(n), str(steps), repr(dt)], capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        return {"n": n, "error": proc.stderr.strip()[-2000:]}
    m = json.loads(proc.stdout)
    # What a run of this size must hold, at the least: the states of N + 1 agents
    # (x, and the held u and the last broadcast (x, v) of each follower), the graph as
    # CSR (8 B column + 8 B weight per edge, 8 B per row, pinning and in-degree) and the
    # requested output (the summary frame).
    state = (n + 1) * 8 + n * 8 * 3
    graph = m["edges"] * 16 + (n + 1) * 8 + 2 * n * 8
    floor = state + graph + m["summary_bytes"]
    rust_peak = m["hwm_after_run"] - m["rss_before_run"]
    peak = m["hwm_bytes"]
    return {
        "n": n,
        "steps": steps,
        "edges": m["edges"],
        "wall_seconds": wall,
        "build_scenario_seconds": m["build_seconds"],
        "scenario_desc_seconds": m["desc_seconds"],
        "simulate_seconds": m["simulate_seconds"],
        "peak_rss_bytes": peak,
        "ru_maxrss_bytes": m["ru_maxrss_bytes"],
        "rss_bytes": {k: m[k] for k in ("rss_after_import", "rss_after_scenario", "rss_after_desc", "rss_before_run")},
        "rust_run_extra_peak_bytes": rust_peak,
        "state_graph_output_bytes": floor,
        "estimate": m["estimate"],
        "ratio_peak_over_state_graph_output": peak / floor,
        "ratio_peak_minus_import_over_state_graph_output": (peak - m["rss_after_import"]) / floor,
        "ratio_rust_run_peak_over_state_graph_output": rust_peak / floor,
        "notes": "peak: VmHWM of the child (its own peak resident set: Python scenario objects and the desc "
        "dicts included). ru_maxrss is reported too, but Linux carries the parent's peak into a child "
        "across fork/exec, so it is only the child's own peak when this runs first (as it does); "
        "rust_run_extra_peak: VmHWM after the run minus VmRSS just before it",
    }


# -- sweep ----------------------------------------------------------------------------


def bench_sweep(quick: bool) -> dict[str, Any]:
    runs, dt, t_end = (200, 1e-3, 10.0) if quick else (2_000, 1e-3, 10.0)
    base = presets.sinha2017(dt=dt, t_end=t_end)
    ks = np.linspace(5.0, 30.0, runs)
    overrides = [{"controller.K": float(k)} for k in ks]
    out: dict[str, Any] = {"runs": runs, "k_range": [5.0, 30.0], "dt": dt, "t_end": t_end}
    frames = {}
    numba_f: tuple[float, Any] | None = None
    if baselines_numba is not None:
        log("sweep: compiling (f), the numba prange ensemble")
        baselines_numba.paper_sweep_numba(ks[:2], t_end=10 * dt, dt=dt)
    build_example("sweep_hardcoded")  # before the timed rounds
    hard: dict[int, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as folder:
        np.asarray(ks, dtype="<f8").tofile(Path(folder) / "k.f64")
        # etsmc at 2 threads, (f) and (h) alternate, best of two each (this machine's
        # speed drifts).
        for rep in range(2):
            for threads in (1, 2) if rep == 0 else (2,):
                log(f"sweep: {runs} runs, rayon threads = {threads}")
                seconds, frame = best_of(1, lambda threads=threads: etsmc.sweep(base, overrides, threads=threads))
                frames[threads] = frame
                key = f"seconds_threads_{threads}"
                out[key] = min(out.get(key, seconds), seconds)
                out[f"runs_per_second_threads_{threads}"] = runs / out[key]
            if baselines_numba is not None:
                log(f"sweep: (f) numba prange over {runs} runs (round {rep + 1} of 2)")
                run_f = best_of(1, lambda: baselines_numba.paper_sweep_numba(ks, t_end=t_end, dt=dt))
                numba_f = run_f if numba_f is None else min(numba_f, run_f, key=lambda r: r[0])
            for threads in (1, 2) if rep == 0 else (2,):
                log(f"sweep: (h) the hard-coded Rust sweep, threads = {threads}")
                h = hardcoded_sweep(Path(folder), t_end, dt, threads)
                if h["seconds"] is None or h["seconds"] < hard.get(threads, {"seconds": np.inf})["seconds"]:
                    hard[threads] = h
    out["numba_f"] = numba_sweep(numba_f, frames[2], out["seconds_threads_2"])
    out["hardcoded_h"] = hardcoded_sweep_report(hard, frames[2], out["seconds_threads_2"], numba_f)
    try:
        import distributed
    except ImportError:
        out["dask"] = {"note": "dask.distributed not installed: skipped"}
    else:
        log("sweep: dask LocalCluster, 2 worker processes x 1 thread")
        start = time.perf_counter()
        with (
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
            as cluster,
            distributed.Client(cluster) as client,
        ):
            startup = time.perf_counter() - start
            seconds, frames["dask"] = best_of(1, lambda: etsmc.sweep(base, overrides, executor=client))
        out["dask"] = {
            "cluster_startup_seconds": startup,
            "seconds": seconds,
            "runs_per_second": runs / seconds,
            "overhead_over_rayon_2_threads": seconds / out["seconds_threads_2"],
        }
    out["speedup_threads_1_to_2"] = out["seconds_threads_1"] / out["seconds_threads_2"]
    out["identical_frames"] = all(f.equals(frames[1]) for f in frames.values())
    out["failed_runs"] = int(frames[1]["error"].is_not_null().sum())
    return out


def hardcoded_sweep(folder: Path, t_end: float, dt: float, threads: int) -> dict[str, Any]:
    """(h): the hard-coded Rust sweep on the gains of ``folder/k.f64``, blocks of 16 runs;
    each run's final states (leader first) and follower events are returned as arrays."""
    exe, why = build_example("sweep_hardcoded")
    if exe is None:
        return {"seconds": None, "note": why}
    cmd = [str(exe), str(folder), repr(t_end), repr(dt), str(threads), "16"]
    out = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    out["x"] = np.fromfile(folder / "x_final.f64", dtype="<f8").reshape(-1, 5)
    out["events_per_follower"] = np.fromfile(folder / "events.u64", dtype="<u8").reshape(-1, 4)
    return out


def hardcoded_sweep_report(
    hard: dict[int, dict[str, Any]], frame: Any, t2: float, run_f: tuple[float, Any] | None
) -> dict[str, Any]:
    """(h) against etsmc's sweep at 2 threads and (f): runs per second, and each run's
    event total and largest final error against etsmc's, bit for bit."""
    if hard[2]["seconds"] is None:
        return {"note": hard[2]["note"]}
    runs = frame.height
    x, ev = hard[2]["x"], hard[2]["events_per_follower"]
    final_max = np.abs(x[:, 1:] - x[:, :1]).max(axis=1)
    mine = frame["final_error_max"].to_numpy()
    out: dict[str, Any] = {
        **{f"seconds_threads_{t}": hard[t]["seconds"] for t in (1, 2)},
        **{f"runs_per_second_threads_{t}": runs / hard[t]["seconds"] for t in (1, 2)},
        "ratio_etsmc_threads_2_over_hardcoded_h_threads_2": ratio(
            "sweep: etsmc (2 threads) runs/s over (h) (2 threads)", hard[2]["seconds"] / t2, "the practical limit"
        ),
        "agreement_with_etsmc": {
            "runs_with_other_event_total": int((ev.sum(axis=1) != frame["events_total"].to_numpy()).sum()),
            "runs_with_other_final_error_max_bits": int((final_max.view("<u8") != mine.view("<u8")).sum()),
            "same_runs_as_threads_1": bool(
                np.array_equal(hard[1]["x"].view("<u8"), x.view("<u8"))
                and np.array_equal(hard[1]["events_per_follower"], ev)
            ),
        },
        "note": "best of two at 2 threads (one at 1 thread), alternating with etsmc and (f); seconds timed "
        "inside the program (no process start); blocks of 16 runs as lanes, etsmc's block kernels",
    }
    if run_f is not None:
        out["ratio_hardcoded_h_threads_2_over_numba_f"] = ratio(
            "sweep: (h) (2 threads) runs/s over numba (f)", run_f[0] / hard[2]["seconds"], "a perfect etsmc"
        )
    return out


def numba_sweep(run_f: tuple[float, Any] | None, frame: Any, t2: float) -> dict[str, Any]:
    """(f) against etsmc's sweep at 2 threads: runs per second and each run's agreement."""
    if run_f is None:
        return numba_skipped()
    seconds, f = run_f
    runs = frame.height
    ev = frame["events_total"].to_numpy()
    rel = np.abs(f["events_total"] - ev) / ev
    return {
        "seconds": seconds,
        "runs_per_second": runs / seconds,
        "ratio_etsmc_threads_2_over_numba_f": ratio(
            "sweep: etsmc (2 threads) runs/s over numba (f)", seconds / t2, "goal >= 3"
        ),
        "agreement_with_etsmc": {
            "max_abs_diff_final_error_max": float(np.abs(frame["final_error_max"].to_numpy() - f["final_error_max"]).max()),
            "runs_with_other_event_total": int((ev != f["events_total"]).sum()),
            "max_events_relative_difference": float(rel.max()),
            "events_total_relative_difference": float(abs(int(f["events_total"].sum()) - int(ev.sum())) / ev.sum()),
        },
        "threading_layer": threading_layer(),
        "note": "best of two, alternating with etsmc at 2 threads; compiled first; numba's own threads; "
        "event totals differ run by run where the last-bit rounding of cbrt in f_1 (numba's against "
        "etsmc's) is amplified by the chattering of large gains, not in their sum",
    }


def bench_list(quick: bool) -> dict[str, Any]:
    """A swarm written as a list of followers against the same followers as a
    FollowerTable: making the Scenario (read and checked in Rust; a list is grouped into
    kinds first, in Rust) and running five steps. Two lists: the table's followers
    (``tuple(table)``: followers of a kind share their field objects) and the same
    followers written one by one as a user writes them (each with tuples of its own, made
    of the same few dynamics strings). The Follower objects themselves are the user's
    and are made before the clock starts (their cost is reported apart)."""
    n = 10_000 if quick else 100_000
    swarm = generators.swarm(n, t_end=5e-3, dt=1e-3, seed=0, record="summary")
    table = swarm.followers
    t_objects, listed = best_of(1, lambda: tuple(table))
    kinds = [list(k.dynamics) for k in table.kinds]
    written = tuple(
        etsmc.Follower(dynamics=kinds[q], x0=x, disturbance="0")
        for q, x in zip(table.kind.tolist(), table.x0[:, 0].tolist(), strict=True)
    )
    assert written == listed

    def make(followers: Any) -> Any:
        return lambda: etsmc.simulate(dataclasses.replace(swarm, followers=followers), threads=1)

    def build(followers: Any) -> Any:
        return lambda: dataclasses.replace(swarm, followers=followers)

    # Alternating, best of five each: this machine's speed drifts.
    t_table_build = t_list_build = t_written_build = t_table = t_list = float("inf")
    for _ in range(5):
        t_table_build = min(t_table_build, best_of(1, build(table))[0])
        t_list_build = min(t_list_build, best_of(1, build(listed))[0])
        t_written_build = min(t_written_build, best_of(1, build(written))[0])
        t_table = min(t_table, best_of(1, make(table))[0])
        t_list = min(t_list, best_of(1, make(listed))[0])
    ratio("list: build, tuple(table) over the table", t_list_build / t_table_build, "goal <= 1.5")
    ratio("list: build, written one by one over the table", t_written_build / t_table_build, "goal <= 1.5")
    dicts = _bench_dict_list(swarm, kinds)
    return {
        **dicts,
        "followers": n,
        "follower_objects_seconds": t_objects,
        "table_build_seconds": t_table_build,
        "list_build_seconds": t_list_build,
        "written_list_build_seconds": t_written_build,
        "table_build_and_5_steps_seconds": t_table,
        "list_build_and_5_steps_seconds": t_list,
        "ratio_list_over_table_build": t_list_build / t_table_build,
        "ratio_written_list_over_table_build": t_written_build / t_table_build,
        "ratio_list_over_table_build_and_5_steps": t_list / t_table,
        "goal": "list <= 1.5x table (building and converting)",
    }


def _bench_dict_list(swarm: Any, kinds: list[list[str]]) -> dict[str, Any]:
    """The same swarm as a dict of the file's structure (``Scenario.from_dict``): its
    followers as a list of follower dicts, written one by one (each with a list of its
    own of the same few dynamics strings), against the table's columns. The dicts are
    made before the clock starts; so is a TOML file of the same followers (``[[followers]]``
    tables, the graph's columns as arrays), whose parsing (``tomllib``, Python's) is timed
    apart from reading what it parsed (each of its strings a new object)."""
    table = swarm.followers
    by_table = swarm.to_dict()
    followers = [
        {"dynamics": list(kinds[q]), "x0": x, "disturbance": "0"}
        for q, x in zip(table.kind.tolist(), table.x0[:, 0].tolist(), strict=True)
    ]
    by_list = {**by_table, "followers": followers}
    assert etsmc.Scenario.from_dict(by_list) == etsmc.Scenario.from_dict(by_table)
    # In the file the graph's columns are lists (as the table's, read as columns).
    graph = {
        "edges": {k: v.tolist() for k, v in by_table["graph"]["edges"].items()},
        "pinning": by_table["graph"]["pinning"].tolist(),
    }
    in_file = {**by_list, "graph": graph}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "swarm.toml"
        path.write_text(_toml.dumps(in_file))
        t_parse, parsed = best_of(3, lambda: _toml.load(path))
    t_table = t_list = t_parsed = float("inf")
    for _ in range(5):  # alternating, best of five each
        t_table = min(t_table, best_of(1, lambda: etsmc.Scenario.from_dict(by_table))[0])
        t_list = min(t_list, best_of(1, lambda: etsmc.Scenario.from_dict(by_list))[0])
        t_parsed = min(t_parsed, best_of(1, lambda: etsmc.Scenario.from_dict(parsed))[0])
    ratio("list: from_dict, a list of follower dicts over the table", t_list / t_table, "goal <= 1.5")
    ratio("list: from_dict, the parsed TOML file over the table", t_parsed / t_table, "reported")
    log(f"list: parsing the TOML file of {len(table)} [[followers]] (tomllib) {t_parse:.2f} s, apart")
    return {
        "table_dict_seconds": t_table,
        "dict_list_seconds": t_list,
        "ratio_dict_list_over_table_dict": t_list / t_table,
        "toml_parse_seconds": t_parse,
        "parsed_toml_from_dict_seconds": t_parsed,
        "ratio_parsed_toml_over_table_dict": t_parsed / t_table,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    parser.add_argument("--only", choices=NAMES, action="append", help="run only this comparison (repeatable)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    names = [n for n in NAMES if n in args.only] if args.only else list(NAMES)
    report: dict[str, Any] = {"machine": machine(), "quick": args.quick}
    bench = {
        "paper": bench_paper,
        "swarm": bench_swarm,
        "memory": bench_memory,
        "sweep": bench_sweep,
        "list": bench_list,
        "located": bench_located,
    }
    for name in names:
        start = time.perf_counter()
        report[name] = bench[name](args.quick)
        log(f"{name}: done in {time.perf_counter() - start:.1f} s")
    text = json.dumps(report, indent=2)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
