//! Many runs at once: parallel over runs (each run sequential), results in input order.

use std::sync::atomic::{AtomicBool, Ordering};
use std::vec::Vec;

use rayon::prelude::*;

use super::desc::ScenarioDesc;
use super::error::SimError;
use super::harness::{on_threads, run_with};
use super::path::FieldPath;
use super::record::SimOutput;
use super::schema::{apply_override, read};
use super::value::Value;

/// Runs every scenario with `threads` worker threads (`None`: all cores). Each entry is
/// `Some(Ok(output))`, `Some(Err(error))` for a run that failed (the others are kept), or
/// `None` for a run not finished because `stop` was set. The outputs do not depend on
/// `threads`: each run is computed by one thread, the same way. A `threads` above
/// [`MAX_THREADS`](super::MAX_THREADS) is capped to it.
pub fn sweep(
    descs: &[ScenarioDesc],
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Result<SimOutput, SimError>>> {
    let one = |d: &ScenarioDesc| {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        run_one(d, stop)
    };
    over_runs(descs, threads, one)
}

/// The overrides of one run: `(path, value)` pairs, applied in order.
pub type Overrides = Vec<(FieldPath, Value)>;

/// Runs `base` once per entry of `runs`, each with its overrides applied to the tree
/// (see [`apply_override`]) and the tree read and built again, in parallel over runs as
/// [`sweep`] does. `summary_only`: every run records its summary only. An override or a
/// scenario that does not read or build is that run's error; the others are kept.
pub fn sweep_overrides(
    base: &Value,
    runs: &[Overrides],
    summary_only: bool,
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Result<SimOutput, SimError>>> {
    let one = |overrides: &Overrides| -> Option<Result<SimOutput, SimError>> {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let mut tree = base.clone();
        for (path, value) in overrides {
            if let Err(e) = apply_override(&mut tree, path, value.clone()) {
                return Some(Err(e));
            }
        }
        let mut desc = match read(&tree) {
            Ok(d) => d,
            Err(e) => return Some(Err(e)),
        };
        drop(tree);
        if summary_only {
            desc.recording.trajectory = false;
            desc.recording.events = false;
        }
        run_one(&desc, stop)
    };
    over_runs(runs, threads, one)
}

/// Builds and runs one scenario on this thread: `None` when `stop` ended it first.
fn run_one(desc: &ScenarioDesc, stop: &AtomicBool) -> Option<Result<SimOutput, SimError>> {
    let sc = match desc.build() {
        Ok(sc) => sc,
        Err(e) => return Some(Err(e)),
    };
    match run_with(&sc, Some(1), stop) {
        Ok(out) => Some(Ok(out)),
        Err(f) if matches!(f.error, SimError::Interrupted { .. }) => None,
        Err(f) => Some(Err(f.error)),
    }
}

/// `one` over `items` in parallel on `threads` threads (`None`: all cores; see
/// [`on_threads`]), results in input order.
fn over_runs<I: Sync, T: Send>(
    items: &[I],
    threads: Option<usize>,
    one: impl Fn(&I) -> T + Sync + Send,
) -> Vec<T> {
    on_threads(
        threads,
        || items.par_iter().map(&one).collect(),
        || items.iter().map(&one).collect(),
    )
}
