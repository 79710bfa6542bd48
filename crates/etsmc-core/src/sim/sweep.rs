//! Many runs at once: parallel over windows of runs (each window on one thread, its runs
//! of one model stepped together), results in input order.

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::vec;
use std::vec::Vec;

use rayon::prelude::*;

use super::desc::ScenarioDesc;
use super::error::SimError;
use super::event_columns::EventColumns;
use super::failure::SimFailure;
use super::harness::batch::{self, batchable, run_batch};
use super::harness::run_columns;
use super::path::FieldPath;
use super::record::SimOutput;
use super::scenario::Scenario;
use super::schema::Overridden;
use super::threads::on_threads;
use super::value::Value;

/// A sweep's entries as the runs wrote their logs; [`wide`] widens them.
type Entries = Vec<Option<Result<SimOutput<EventColumns>, SimError>>>;

/// Runs every scenario with `threads` worker threads (`None`: all cores). Each entry is
/// `Some(Ok(output))`, `Some(Err(error))` for a run that failed (the others are kept), or
/// `None` for a run not finished because `stop` was set. The outputs do not depend on
/// `threads`: each run is computed by one thread, the same way. A `threads` above
/// [`MAX_THREADS`](super::MAX_THREADS) is capped to it.
///
/// Runs of the same model (see [`ScenarioDesc::same_model`]) with the same step and few
/// agents are stepped together, the agents of one kind in all of them lanes of one
/// program; each gives the same bytes as run alone, and is refused as alone (a run that
/// keeps its event log and takes more than [`LOG_STEPS_MAX`](super::LOG_STEPS_MAX)
/// steps: [`super::run_with`]).
pub fn sweep(
    descs: &[ScenarioDesc],
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Result<SimOutput, SimError>>> {
    wide(over_windows(descs, threads, stop, |d: &ScenarioDesc| {
        d.build().map(|sc| (Cow::Borrowed(d), sc))
    }))
}

/// The entries with every event log widened ([`SimOutput::into_wide`]).
fn wide(entries: Entries) -> Vec<Option<Result<SimOutput, SimError>>> {
    entries
        .into_iter()
        .map(|e| e.map(|r| r.map(SimOutput::into_wide)))
        .collect()
}

/// The overrides of one run: `(path, value)` pairs, applied in order.
pub type Overrides = Vec<(FieldPath, Value)>;

/// Runs `base` (a tree with some overrides applied already) once per entry of `runs`,
/// each with its overrides applied to the tree (see [`Overridden::apply`]) and the tree
/// read and built again, in parallel over runs as [`sweep`] does (and batched as it
/// does). `summary_only`: every run records its summary only. An override or a scenario
/// that does not read or build is that run's error, named as the overrides wrote it; the
/// others are kept.
pub fn sweep_overrides(
    base: &Overridden,
    runs: &[Overrides],
    summary_only: bool,
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Result<SimOutput, SimError>>> {
    let built = |overrides: &Overrides| -> Result<(Cow<'_, ScenarioDesc>, Scenario), SimError> {
        let mut tree = base.clone();
        for (path, value) in overrides {
            tree.apply(path, value.clone())?;
        }
        let mut desc = tree.read()?;
        if summary_only {
            desc.recording.trajectory = false;
            desc.recording.events = false;
        }
        let sc = desc.build().map_err(|e| tree.names.name(e))?;
        Ok((Cow::Owned(desc), sc))
    };
    wide(over_windows(runs, threads, stop, built))
}

/// Runs per window at most: a window's runs are read, built and run by one task. One
/// block of the evaluator's lanes; a stopped sweep loses the window in flight on each
/// thread (its runs end together), so not more.
const WINDOW: usize = 16;

/// Cuts `items` into windows of consecutive runs, parallel over windows (results in input
/// order); in each, `built` gives every run's description and its built scenario, and
/// the runs are run by [`run_window`]. Every thread gets a window when there are fewer than [`WINDOW`]
/// runs per thread, and the results do not depend on how the runs are cut.
fn over_windows<'a, I: Sync>(
    items: &'a [I],
    threads: Option<usize>,
    stop: &AtomicBool,
    built: impl Fn(&'a I) -> Result<(Cow<'a, ScenarioDesc>, Scenario), SimError> + Sync + Send,
) -> Entries {
    let window = |chunk: &'a [I]| -> Entries {
        if stop.load(Ordering::Relaxed) {
            return chunk.iter().map(|_| None).collect();
        }
        run_window(chunk.iter().map(&built), stop)
    };
    on_threads(
        threads,
        || {
            let len = items.len().div_ceil(rayon::current_num_threads());
            let pieces: Vec<_> = items.chunks(len.clamp(1, WINDOW)).collect();
            let parts: Vec<_> = pieces.into_par_iter().map(window).collect();
            parts.into_iter().flatten().collect()
        },
        || items.chunks(WINDOW).flat_map(window).collect(),
    )
}

/// Runs the runs of one window on this thread, each built when it is taken from `built`:
/// the runs that share a model and can be batched (see [`batchable`]) together, the
/// others alone as soon as they are built (so a window of large runs holds one at a
/// time, as a run alone does).
fn run_window<'a>(
    built: impl ExactSizeIterator<Item = Result<(Cow<'a, ScenarioDesc>, Scenario), SimError>>,
    stop: &AtomicBool,
) -> Entries {
    let mut out: Entries = vec![None; built.len()];
    // The runs to batch, grouped by model in order of their first run.
    let mut groups: Vec<Vec<(usize, Cow<'a, ScenarioDesc>, Scenario)>> = Vec::new();
    for (i, run) in built.enumerate() {
        match run {
            Err(e) => out[i] = Some(Err(e)),
            Ok((_, sc)) if !batch::small(&sc) => out[i] = finished(run_columns(&sc, Some(1), stop)),
            Ok((d, sc)) => {
                let joins = |g: &&mut Vec<(usize, Cow<'a, ScenarioDesc>, Scenario)>| {
                    batchable(&g[0].2, &sc) && g[0].1.same_model(&d)
                };
                match groups.iter_mut().find(joins) {
                    Some(g) => g.push((i, d, sc)),
                    None => groups.push(vec![(i, d, sc)]),
                }
            }
        }
    }
    for g in groups {
        let scs: Vec<&Scenario> = g.iter().map(|r| &r.2).collect();
        let results = if let [sc] = scs[..] {
            vec![run_columns(sc, Some(1), stop)]
        } else {
            run_batch(&scs, stop)
        };
        for (r, result) in g.iter().zip(results) {
            out[r.0] = finished(result);
        }
    }
    out
}

/// A sweep's entry for a run's result: `None` for a run that `stop` interrupted.
fn finished(
    result: Result<SimOutput<EventColumns>, SimFailure<EventColumns>>,
) -> Option<Result<SimOutput<EventColumns>, SimError>> {
    match result {
        Ok(output) => Some(Ok(output)),
        Err(f) if matches!(f.error, SimError::Interrupted { .. }) => None,
        Err(f) => Some(Err(f.error)),
    }
}
