//! `simulate` (build, run with the interpreter released, hand back the columns as a
//! [`SimResult`]), `estimate`, `sweep` and `check` (the graph report).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use etsmc_core::sim::{GraphReport, Scenario, SimError, run_columns, sweep_overrides};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::args;
use crate::errors::{Error, guard, panic_error};
use crate::result::{SimResult, summary_dict};
use crate::spec::{Spec, overrides, tree_with};

/// Wall time between two checks for signals (Ctrl-C) during a run.
const SIGNAL_INTERVAL: Duration = Duration::from_millis(50);

/// Runs `work` on a worker thread with the interpreter released, while this (the main)
/// thread checks for signals every [`SIGNAL_INTERVAL`]; a signal sets the stop flag the
/// work polls, and its exception is returned beside the work's result. The worker wakes
/// this thread when it is done, so a run returns as soon as it ends (not at the next
/// check). A panic in the work comes back as `Err(payload)`.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> (std::thread::Result<T>, Option<PyErr>) {
    let stop = AtomicBool::new(false);
    let mut signal: Option<PyErr> = None;
    let done = AtomicBool::new(false);
    let outcome = py.detach(|| {
        let waiting = std::thread::current();
        std::thread::scope(|scope| {
            let handle = scope.spawn(|| {
                let out = catch_unwind(AssertUnwindSafe(|| work(&stop)));
                // Wake the waiting thread now instead of at its next signal check. `done`
                // is set first: `is_finished` turns true only after this closure returns,
                // so a wake-up between the two would be lost on it.
                done.store(true, Ordering::Release);
                waiting.unpark();
                out
            });
            while !done.load(Ordering::Acquire) {
                std::thread::park_timeout(SIGNAL_INTERVAL);
                if signal.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    signal = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
            handle.join().unwrap_or_else(Err)
        })
    });
    (outcome, signal)
}

fn refuse_over_budget(scenario: &Scenario, budget: Option<u64>) -> PyResult<()> {
    let Some(budget) = budget else {
        return Ok(());
    };
    let est = scenario.estimate();
    if est.total_bytes() <= budget {
        return Ok(());
    }
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    Err(Error::from(SimError::config(
        "memory_budget",
        format!(
            "the run may need {:.1} MiB (trajectory {:.1} MiB, event log up to {:.1} MiB, working state {:.1} MiB), above the budget of {:.1} MiB; record less with record_every > 1, record = \"events\" (no trajectory) or record = \"summary\" (O(N) memory), or raise memory_budget",
            mib(est.total_bytes()),
            mib(est.trajectory_bytes),
            mib(est.events_bytes_max),
            mib(est.working_bytes),
            mib(budget)
        ),
    ))
    .into())
}

/// Runs a `Spec`; raises `GraphError` for unreachable followers and `ConfigError` for
/// a run above the budget, before any work, `SimulationError` with the partial result
/// when a state blows up, and `KeyboardInterrupt` (or whatever a signal handler raised)
/// when interrupted. `threads`: worker threads for a large swarm, 1 to `MAX_THREADS`
/// (`None`: all cores; results do not depend on it). `memory_budget`: bytes, 0 to
/// 2**63; a run whose estimate exceeds it is refused. Both take any object: a bad one
/// is a `ConfigError`.
#[pyfunction]
#[pyo3(signature = (spec, /, *, threads=None, memory_budget=None))]
pub fn simulate(
    py: Python<'_>,
    spec: &Spec,
    threads: Option<&Bound<'_, PyAny>>,
    memory_budget: Option<&Bound<'_, PyAny>>,
) -> PyResult<SimResult> {
    let threads = args::threads(threads)?;
    let memory_budget = args::memory_budget(memory_budget)?;
    let scenario = guard(|| spec.scenario().map_err(Into::into))?;
    refuse_over_budget(&scenario, memory_budget)?;
    let (outcome, signal) = interruptible(py, |stop| run_columns(&scenario, threads, stop));
    if let Some(e) = signal {
        return Err(e);
    }
    match outcome {
        Err(payload) => Err(panic_error(payload)),
        Ok(Ok(out)) => guard(|| SimResult::new(py, out, threads)),
        Ok(Err(failure)) => {
            let partial = guard(|| SimResult::new(py, *failure.partial, threads))?;
            Err(Error {
                error: failure.error,
                partial: Some(Py::new(py, partial)?),
            }
            .into())
        }
    }
}

/// The memory a run of `spec` needs, before it starts: `trajectory_bytes` (exact),
/// `events_bytes_max` (if every follower fired at every step), `working_bytes`,
/// `total_bytes`.
#[pyfunction]
#[pyo3(signature = (spec, /))]
pub fn estimate<'py>(py: Python<'py>, spec: &Spec) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let est = spec.scenario()?.estimate();
        let d = PyDict::new(py);
        d.set_item("trajectory_bytes", est.trajectory_bytes)?;
        d.set_item("events_bytes_max", est.events_bytes_max)?;
        d.set_item("working_bytes", est.working_bytes)?;
        d.set_item("total_bytes", est.total_bytes())?;
        Ok(d)
    })
}

/// Runs the scenario `data` (a scenario dict with the overrides `base` applied, read into
/// its tree once) once per entry of `runs` (each an iterable of `(key, value)`
/// overrides, applied to the tree in the core), parallel over runs in Rust (each run
/// sequential, summary only). Returns `(results, interrupted)`: for each run its summary
/// columns, or the error message of a run that failed (a bad override too; the others
/// are kept), or `None` if the sweep was interrupted first.
#[pyfunction]
#[pyo3(signature = (data, runs, /, *, base=None, threads=None))]
pub fn sweep<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    runs: &Bound<'py, PyAny>,
    base: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyList>, bool)> {
    let threads = args::threads(threads)?;
    let tree = guard(|| Ok(tree_with(data, base)?))?;
    let items: Vec<Bound<'py, PyAny>> = guard(|| runs.try_iter()?.collect::<PyResult<_>>())?;
    // The runs whose overrides convert go to the core; the others keep their message.
    let mut valid = Vec::with_capacity(items.len());
    let mut failed: Vec<Option<String>> = Vec::with_capacity(items.len());
    for r in &items {
        match overrides(r) {
            Ok(o) => {
                valid.push(o);
                failed.push(None);
            }
            Err(e) => failed.push(Some(e.error.to_string())),
        }
    }
    let (outcome, signal) = interruptible(py, |stop| {
        sweep_overrides(&tree, &valid, true, threads, stop)
    });
    let results = match outcome {
        Ok(r) => r,
        Err(payload) => return Err(panic_error(payload)),
    };
    let out = PyList::empty(py);
    let mut it = results.into_iter();
    for f in failed {
        match f {
            Some(msg) => out.append(msg)?,
            None => match it.next().flatten() {
                None => out.append(py.None())?,
                Some(Ok(run)) => out.append(summary_dict(py, run.summary)?)?,
                Some(Err(e)) => out.append(e.to_string())?,
            },
        }
    }
    let interrupted = signal.is_some();
    if let Some(e) = signal {
        // Hand the finished runs back with the interrupt: `e.args` stays, `.partial` is added.
        e.value(py).setattr("partial", (out.clone(), true))?;
        return Err(e);
    }
    Ok((out, interrupted))
}

/// The graph report of the scenario `data` (a scenario dict, with `overrides` applied):
/// reachability, eig(L), lambda_2, warnings. Unreachable followers are reported, not
/// raised.
#[pyfunction]
#[pyo3(signature = (data, overrides=None, /))]
pub fn check<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    overrides: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let tree = tree_with(data, overrides)?;
        let desc = tree.read().map_err(Error::from)?;
        // eig(L) of a large graph with cycles takes a while: release the interpreter.
        let report = py
            .detach(|| catch_unwind(AssertUnwindSafe(|| desc.check())))
            .map_err(panic_error)?
            .map_err(|e| Error::from(tree.names.name(e)))?;
        report_dict(py, report)
    })
}

fn report_dict(py: Python<'_>, r: GraphReport) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("reachable", r.reachable)?;
    d.set_item("unreachable", PyList::new(py, r.unreachable)?)?;
    d.set_item("eig_l", PyList::new(py, r.eig_l)?)?;
    d.set_item("lambda2", r.lambda2)?;
    d.set_item("warnings", PyList::new(py, r.warnings)?)?;
    Ok(d)
}
