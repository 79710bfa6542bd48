//! Many runs at once: parallel over runs (each run sequential), results in input order.

use std::sync::atomic::{AtomicBool, Ordering};
use std::vec::Vec;

use rayon::prelude::*;

use super::desc::ScenarioDesc;
use super::error::SimError;
use super::harness::{MAX_THREADS, run_with};
use super::record::SimOutput;

/// Runs every scenario with `threads` worker threads (`None`: all cores). Each entry is
/// `Some(Ok(output))`, `Some(Err(error))` for a run that failed (the others are kept), or
/// `None` for a run not finished because `stop` was set. The outputs do not depend on
/// `threads`: each run is computed by one thread, the same way. A `threads` above
/// [`MAX_THREADS`] is capped to it.
pub fn sweep(
    descs: &[ScenarioDesc],
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Result<SimOutput, SimError>>> {
    let one = |d: &ScenarioDesc| -> Option<Result<SimOutput, SimError>> {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let sc = match d.build() {
            Ok(sc) => sc,
            Err(e) => return Some(Err(e)),
        };
        match run_with(&sc, Some(1), stop) {
            Ok(out) => Some(Ok(out)),
            Err(f) if matches!(f.error, SimError::Interrupted { .. }) => None,
            Err(f) => Some(Err(f.error)),
        }
    };
    let all = || descs.par_iter().map(one).collect::<Vec<_>>();
    match threads {
        Some(1) => descs.iter().map(one).collect(),
        Some(t) => match rayon::ThreadPoolBuilder::new()
            .num_threads(t.min(MAX_THREADS))
            .build()
        {
            Ok(pool) => pool.install(all),
            Err(_) => descs.iter().map(one).collect(),
        },
        None => all(),
    }
}
