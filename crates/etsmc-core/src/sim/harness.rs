//! The reference simulation (README, Semantics): fixed-step RK4 on `t_k = k dt`, controls
//! held over each step, all triggers evaluated on the same post-step state, all firing
//! agents updated together.
//!
//! Large swarms run data-parallel over agents (rayon). The work is cut into fixed chunks
//! of [`CHUNK`] agents whatever the thread count, and no value computed in a pass depends
//! on another agent of the same pass, so the results are bit-identical for any number of
//! threads.

use std::boxed::Box;
use std::sync::atomic::{AtomicBool, Ordering};
use std::vec;
use std::vec::Vec;

use rayon::prelude::*;

use super::blame::{self, Bad};
use super::chunk_log::ChunkLog;
use super::chunks::{self, CHUNK, Cut, PARALLEL_MIN, Rates, Stepped};
use super::error::SimError;
use super::event_columns::{EventColumns, EventSink, check_log_steps, event_bytes};
use super::events::Events;
use super::failure::{SimFailure, refused, stopped_at_start};
use super::kernels::{self, DYNAMIC_M, Plan, StageCaches};
use super::local_pass::{self, LocalChunk, LocalView};
use super::lu::StoppableLu;
use super::record::{SimOutput, Summary, Trajectory};
use super::scenario::{Law, Scenario};
use super::stats::{FollowerStats, LogOrder, summarize};
use super::threads::on_threads;
use crate::trigger::{Decision, TriggerState};

/// Memory a run needs, computed before it starts (bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputEstimate {
    /// The recorded trajectory (exact).
    pub trajectory_bytes: u64,
    /// The event log if every follower fired at every step (an upper bound).
    pub events_bytes_max: u64,
    /// Working state: states, RK4 stages, controls, triggers, graph.
    pub working_bytes: u64,
}

impl OutputEstimate {
    /// The sum of the three (saturating).
    pub fn total_bytes(&self) -> u64 {
        self.trajectory_bytes
            .saturating_add(self.events_bytes_max)
            .saturating_add(self.working_bytes)
    }
}

/// Runs the scenario to the end, sequentially ([`run_with`], its refusals too).
pub fn run(scenario: &Scenario) -> Result<SimOutput, SimFailure> {
    run_with(scenario, Some(1), &AtomicBool::new(false))
}

/// The result of a run whose event log is in the form the run wrote it.
pub type ColumnsResult = Result<SimOutput<EventColumns>, SimFailure<EventColumns>>;

/// Runs the scenario with `threads` worker threads (`None`: rayon's global pool, i.e. all
/// cores; `Some(1)`: sequential; more than [`MAX_THREADS`](super::MAX_THREADS): that many). Setting `stop`
/// ends the run within one step (or one column of the factorization of `H` the
/// centralized laws make first) with [`SimError::Interrupted`]; its partial result
/// holds the trajectory and events recorded so far but an empty summary (building it
/// sorts every inter-event time, a cost that grows with the log; a stopped run returns
/// at once). Results do not depend on `threads`. The event log is widened from the one
/// the run wrote ([`run_columns`]), and a run that keeps it and takes more than
/// [`LOG_STEPS_MAX`](super::LOG_STEPS_MAX) steps is refused as there.
pub fn run_with(
    scenario: &Scenario,
    threads: Option<usize>,
    stop: &AtomicBool,
) -> Result<SimOutput, SimFailure> {
    run_columns(scenario, threads, stop)
        .map(SimOutput::into_wide)
        .map_err(SimFailure::into_wide)
}

/// The refusal of a run that keeps its event log and takes more than
/// [`LOG_STEPS_MAX`](super::LOG_STEPS_MAX) steps (the log's indices are u32), for every
/// path that starts runs (alone, in a sweep batch).
pub(crate) fn log_refusal(scenario: &Scenario) -> Option<SimFailure<EventColumns>> {
    if !scenario.recording.events {
        return None;
    }
    check_log_steps(scenario.steps)
        .err()
        .map(|e| refused(scenario, e))
}

/// [`run_with`], the event log as the run wrote it ([`EventColumns`]: u32 indices, a
/// sampled run's times not stored), so that nothing is widened or copied.
///
/// A run that keeps its event log and takes more than
/// [`LOG_STEPS_MAX`](super::LOG_STEPS_MAX) steps is refused before it starts (a
/// [`SimError::Config`] on `simulation.record`): the log's indices are u32.
pub fn run_columns(
    scenario: &Scenario,
    threads: Option<usize>,
    stop: &AtomicBool,
) -> ColumnsResult {
    if let Some(refusal) = log_refusal(scenario) {
        return Err(refusal);
    }
    if let Events::Located(p) = &scenario.events {
        // Sequential: one integration of the whole closed loop, stopped at every event.
        return super::located::run(scenario, p, stop);
    }
    if scenario.graph.len() + 1 < PARALLEL_MIN {
        return drive(scenario, false, stop);
    }
    on_threads(
        threads,
        || drive(scenario, true, stop),
        || drive(scenario, false, stop),
    )
}

fn drive(sc: &Scenario, parallel: bool, stop: &AtomicBool) -> ColumnsResult {
    let Some(mut r) = Runner::new(sc, parallel, stop) else {
        return Err(stopped_at_start(sc));
    };
    r.init();
    for k in 0..sc.steps {
        if stop.load(Ordering::Relaxed) {
            let t = k as f64 * sc.dt;
            return Err(r.interrupted(t, k));
        }
        if let Some(bad) = r.step(k) {
            return Err(r.diverged(&bad, k));
        }
        r.tick(k + 1, false);
    }
    Ok(r.finish(sc.steps))
}

// The centralized laws (`paper`, `cancel`): their methods of `Runner`, beside this file.
#[path = "central.rs"]
mod central;

// Runs of one model stepped together (a sweep's batches), beside this file.
#[path = "batch.rs"]
pub(super) mod batch;

impl Scenario {
    /// The memory the run will take, before it starts.
    pub fn estimate(&self) -> OutputEstimate {
        // Saturating: a huge run must read as huge, never wrap around to a small number.
        let mul = |a: u64, b: u64| a.saturating_mul(b);
        let sum = |terms: &[u64]| terms.iter().fold(0u64, |acc, &t| acc.saturating_add(t));
        let (n, m) = (self.followers() as u64, self.m as u64);
        let steps = self.steps as u64;
        let rec = self.recording;
        let trajectory_bytes = if rec.trajectory {
            mul(mul(steps / rec.every as u64 + 1, n + 1), 12 + 32 * m)
        } else {
            0
        };
        let in_flight = (rayon::current_num_threads() as u64)
            .max(64)
            .saturating_mul(CHUNK as u64);
        let events_bytes_max = if rec.events {
            let located = matches!(self.events, Events::Located(_));
            let event = event_bytes(self.m, located) as u64;
            // The log's columns; then what is made of it: a sampled run's times (t and
            // iet, 16 bytes, computed from `step` when the result is made), the frame's
            // own columns where a null needs one (iet_steps' values, 4 bytes, 8 where
            // they are widened to i64 (runs of 2^31 steps or more) and `step` beside them;
            // the validity bitmaps of iet and iet_steps, 1 byte; `reason` and the other
            // columns are the log's buffers), the
            // summary's copy of the inter-event times of the chunks of followers in
            // flight (one per thread: their median) with its indices and results, and a
            // parallel `local` run's buffers of one tick per chunk of followers. So the
            // budget bounds the peak of a run whose frames are built.
            let chunk_logs = if self.law == Law::Local && n + 1 >= PARALLEL_MIN as u64 {
                mul(n.div_ceil(CHUNK as u64) * CHUNK as u64, event)
            } else {
                0
            };
            let times = if located { 0 } else { 16 };
            let steps_i32 = steps < 1 << 31;
            let frame = if steps_i32 { 4 + 1 } else { 8 + 8 + 1 };
            sum(&[
                mul(mul(n, steps + 1), event + times + frame),
                mul(mul(n.min(in_flight), steps + 1), 8),
                mul(n, 5 * 8),
                chunk_logs,
            ])
        } else {
            0
        };
        let state = core::mem::size_of::<TriggerState<f64>>() as u64;
        let stats = core::mem::size_of::<FollowerStats>() as u64;
        let decision = core::mem::size_of::<Decision<f64>>() as u64;
        // The buffers `Runner::new` allocates (its fields, in order): x, f, d, xdot of
        // every agent; u, e, sigma, s_ref of every follower; then the centralized laws'
        // rates, decisions, right-hand side, LU pivots and dense H, or the local law's two
        // broadcast tables; trigger states and their index, statistics and the summary
        // (11 columns); the evaluation plan; the graph (CSR, pinning, in-degree); the RK4
        // stages of the chunks in flight (one per thread).
        let per_follower = if self.law == Law::Local {
            m * 8 * 8
        } else {
            sum(&[m * 8 * 6, decision, 8, 16, mul(n, 8)])
        };
        let working_bytes = sum(&[
            mul(mul(n + 1, m), 8 * 4),
            mul(n, sum(&[per_follower, state, 4, stats, 11 * 8])),
            mul(n + 1, 4),
            mul(self.graph.edge_count() as u64, 16),
            mul(n + 1, 8 * 3),
            mul(mul((n + 1).min(in_flight), m), 8 * 10),
        ]);
        OutputEstimate {
            trajectory_bytes,
            events_bytes_max,
            working_bytes,
        }
    }
}

/// The state of one run. [`Scenario::estimate`] (above) counts these buffers: a buffer
/// added here is added there.
struct Runner<'a> {
    sc: &'a Scenario,
    parallel: bool,
    m: usize,
    n: usize,
    cache_mid: Vec<f64>,
    cache_end: Vec<f64>,
    /// Evaluation order of each chunk's agents (grouped by model kind).
    plans: Vec<Plan>,
    /// States, leader first: (N + 1) m.
    x: Vec<f64>,
    /// Nominal drift at the current tick (leader: v0(t, x0)).
    f: Vec<f64>,
    /// Disturbances at the current tick (disturbed agents only; the others' stay 0).
    dtick: Vec<f64>,
    /// True rate at the current tick under the control held before it.
    xdot: Vec<f64>,
    /// Held controls of the followers: N m.
    u: Vec<f64>,
    /// Tracking errors and their rates: N m (the rates only for the centralized laws;
    /// under `local` the errors are written only when the trajectory is recorded).
    e: Vec<f64>,
    edot: Vec<f64>,
    /// The sliding variable the law uses and its rate: N m (the rate only for the
    /// centralized laws; under `local` the variable is written only when the trajectory
    /// is recorded).
    sigma: Vec<f64>,
    sigma_dot: Vec<f64>,
    s_ref: Vec<f64>,
    /// The trigger states (the parameters are the scenario's).
    triggers: Vec<TriggerState<f64>>,
    /// The time-only threshold of each distinct trigger at the current tick.
    thresholds: Vec<f64>,
    /// Centralized laws: this tick's decisions (empty under `local`).
    decisions: Vec<Decision<f64>>,
    /// Local law: the broadcasts neighbours see (state and rate side by side, 2 m per
    /// follower), and the table the current tick writes (swapped in after it).
    published: Vec<f64>,
    next_published: Vec<f64>,
    /// Centralized laws: LU of H and the right-hand side.
    lu: Option<StoppableLu>,
    rhs: Vec<f64>,
    traj: Option<Trajectory>,
    events: Option<EventColumns>,
    /// A parallel `local` run's event buffers, one per chunk of followers (each holds
    /// one tick's events of its chunk at most; empty otherwise).
    chunk_logs: Vec<ChunkLog>,
    /// The chunk buffers hold a tick's events not yet in `events`.
    merge_pending: bool,
    stats: Vec<FollowerStats>,
    tail_count: usize,
}

impl<'a> Runner<'a> {
    /// `None` when `stop` was set while the centralized laws factorized `H`.
    fn new(sc: &'a Scenario, parallel: bool, stop: &AtomicBool) -> Option<Self> {
        // First, so that a stop during it returns before the other buffers exist.
        let lu = StoppableLu::of_law(sc, stop).ok()?;
        let m = sc.m;
        let n = sc.graph.len();
        let na = (n + 1) * m;
        let nf = n * m;
        let rec = sc.recording;
        let traj = rec.trajectory.then(|| {
            let rows = (sc.steps / rec.every + 1) * (n + 1);
            Trajectory::new(m, rows)
        });
        // Room for the most events the run can log (every follower at every step), so the
        // log never grows by copying: pages it does not fill are never touched, and the
        // peak stays within the estimate the memory budget is checked against.
        let events = rec
            .events
            .then(|| EventColumns::reserved(m, n.saturating_mul(sc.steps + 1)));
        let chunk_logs = if rec.events && parallel && sc.law == Law::Local {
            (0..n.div_ceil(CHUNK))
                .map(|_| ChunkLog::with_capacity(m, CHUNK))
                .collect()
        } else {
            Vec::new()
        };
        let mut published = vec![0.0; 2 * nf];
        for i in 0..n {
            for c in 0..m {
                published[2 * m * i + c] = sc.x0[(i + 1) * m + c] - sc.offsets[i * m + c];
            }
        }
        let cache = sc.model.cache_len();
        let plans = (0..n + 1)
            .step_by(CHUNK)
            .map(|a0| Plan::new(&*sc.model, a0, CHUNK.min(n + 1 - a0)))
            .collect();
        let central = sc.law != Law::Local;
        let none = Decision::none();
        Some(Runner {
            sc,
            parallel,
            m,
            n,
            cache_mid: vec![0.0; cache],
            cache_end: vec![0.0; cache],
            plans,
            x: sc.x0.clone(),
            f: vec![0.0; na],
            dtick: vec![0.0; na],
            xdot: vec![0.0; na],
            u: vec![0.0; nf],
            e: vec![0.0; nf],
            edot: if central { vec![0.0; nf] } else { Vec::new() },
            sigma: vec![0.0; nf],
            sigma_dot: if central { vec![0.0; nf] } else { Vec::new() },
            s_ref: vec![0.0; nf],
            triggers: (0..n).map(|i| TriggerState::new(sc.trigger(i))).collect(),
            thresholds: vec![0.0; sc.trigger_kinds().len()],
            decisions: if central { vec![none; n] } else { Vec::new() },
            next_published: published.clone(),
            published,
            lu,
            rhs: vec![0.0; n],
            traj,
            events,
            chunk_logs,
            merge_pending: false,
            stats: vec![FollowerStats::default(); n],
            tail_count: 0,
        })
    }

    /// Rates at `t = 0` and the initial sample of every follower.
    fn init(&mut self) {
        let sc = self.sc;
        sc.model.prepare(0.0, &mut self.cache_end);
        let (cache, x, u) = (&self.cache_end, &self.x, &self.u);
        let rates = Rates {
            m: self.m,
            f: &mut self.f,
            dtick: &mut self.dtick,
            xdot: &mut self.xdot,
        };
        chunks::for_each(self.parallel, rates, CHUNK, |ci, c| {
            kernels::eval_tick(sc, 0.0, cache, ci * CHUNK, x, u, c);
        });
        self.tick(0, true);
    }

    /// RK4 from `t_k` to `t_{k+1}` and the rates there; the non-finite state to report if
    /// any (its agent in `slot`: [`Bad::key`]).
    fn step(&mut self, k: usize) -> Option<Bad> {
        let sc = self.sc;
        let dt = sc.dt;
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let times = [t0 + 0.5 * dt, t1];
        sc.model
            .prepare_two(times, &mut self.cache_mid, &mut self.cache_end);
        let caches = StageCaches {
            mid: &self.cache_mid,
            end: &self.cache_end,
        };
        let (u, plans, m) = (&self.u, &self.plans, self.m);
        let all = Stepped {
            x: &mut self.x,
            rates: Rates {
                m,
                f: &mut self.f,
                dtick: &mut self.dtick,
                xdot: &mut self.xdot,
            },
        };
        let model = &*sc.model;
        let job = |ci: usize, c: Stepped<'_>| {
            let plan = &plans[ci];
            let bad = if m == 1 {
                kernels::step::<1>(model, dt, (t0, t1), &caches, plan, u, c)
            } else {
                kernels::step::<DYNAMIC_M>(model, dt, (t0, t1), &caches, plan, u, c)
            };
            bad.map(|b| Bad {
                slot: ci * CHUNK + b.slot,
                ..b
            })
        };
        // The agent to blame first, whatever the chunk that finds it.
        let stepping = || chunks::find_min(self.parallel, all, CHUNK, job, Bad::key);
        // The last tick's events join the log while the agents step (see `local_update`).
        match self.events.as_mut() {
            Some(log) if self.merge_pending => {
                self.merge_pending = false;
                let parts = &self.chunk_logs;
                rayon::join(stepping, || ChunkLog::append_to(log, parts)).0
            }
            _ => stepping(),
        }
    }

    /// Appends the events a parallel tick left in the chunk buffers to the log.
    fn merge_events(&mut self) {
        if let Some(log) = self.events.as_mut()
            && self.merge_pending
        {
            ChunkLog::append_to(log, &self.chunk_logs);
            self.merge_pending = false;
        }
    }

    /// Everything that happens at grid time `t_k` after the rates are known: errors and
    /// statistics, triggers, control updates, events, recording.
    fn tick(&mut self, k: usize, init: bool) {
        let t = k as f64 * self.sc.dt;
        for (tt, p) in self.thresholds.iter_mut().zip(self.sc.trigger_kinds()) {
            *tt = p.time_threshold(t);
        }
        self.tick_at(k, t, init);
    }

    /// [`Runner::tick`] at `t = k dt` with the time-only thresholds there already in
    /// `thresholds` (a sweep batch computes them once for the runs that share triggers).
    fn tick_at(&mut self, k: usize, t: f64, init: bool) {
        if 2 * k >= self.sc.steps {
            self.tail_count += 1;
        }
        match self.sc.law {
            Law::Local => self.local_update(k, t, init),
            Law::Paper | Law::Cancel => self.central_tick(k, t, init),
        }
        if self.traj.is_some() && k.is_multiple_of(self.sc.recording.every) {
            self.record(t);
        }
    }

    /// The `local` law, one pass over chunks of followers: errors and statistics,
    /// triggers and controls, events; then the new broadcasts become visible. A
    /// sequential pass writes the events into the log; a parallel one into each chunk's
    /// own buffer, appended to the log in chunk order while the next step runs (or when
    /// the run ends). The log is the same either way.
    fn local_update(&mut self, k: usize, t: f64, init: bool) {
        let m = self.m;
        let view = LocalView {
            sc: self.sc,
            k,
            t,
            init,
            x: &self.x,
            xdot: &self.xdot,
            f: &self.f,
            published: &self.published,
            thresholds: &self.thresholds,
            keep: self.traj.is_some(),
        };
        fn pass<S: EventSink>(
            view: &LocalView<'_>,
            ci: usize,
            c: LocalChunk<'_>,
            log: Option<&mut S>,
        ) {
            if c.m == 1 {
                local_pass::local_pass::<1, S>(view, ci * CHUNK, c, log);
            } else {
                local_pass::local_pass::<DYNAMIC_M, S>(view, ci * CHUNK, c, log);
            }
        }
        let all = LocalChunk {
            m,
            triggers: &mut self.triggers,
            u: &mut self.u,
            s_ref: &mut self.s_ref,
            sigma: &mut self.sigma,
            e: &mut self.e,
            stats: &mut self.stats,
            next: &mut self.next_published,
        };
        match (self.parallel, self.events.as_mut()) {
            (false, mut log) => {
                for (ci, c) in all.chunks(CHUNK).enumerate() {
                    pass(&view, ci, c, log.as_deref_mut());
                }
            }
            (true, None) => chunks::for_each(true, all, CHUNK, |ci, c| {
                pass::<EventColumns>(&view, ci, c, None);
            }),
            (true, Some(_)) => {
                let parts = &mut self.chunk_logs;
                debug_assert_eq!(parts.len(), self.n.div_ceil(CHUNK), "one buffer per chunk");
                let pieces: Vec<_> = all.chunks(CHUNK).zip(parts.iter_mut()).collect();
                pieces
                    .into_par_iter()
                    .enumerate()
                    .for_each(|(ci, (c, part))| {
                        part.start(k as u32);
                        pass(&view, ci, c, Some(part));
                    });
                self.merge_pending = true;
            }
        }
        // New broadcasts become visible from the next step on.
        std::mem::swap(&mut self.published, &mut self.next_published);
    }

    fn record(&mut self, t: f64) {
        if let Some(tr) = self.traj.as_mut() {
            tr.push_instant(t, &self.x, &self.e, &self.sigma, &self.u);
        }
    }

    fn finish(mut self, steps: usize) -> SimOutput<EventColumns> {
        self.merge_events();
        self.free_working();
        let summary = summarize(
            &self.stats,
            self.events.as_ref(),
            steps,
            self.tail_count,
            self.sc.dt,
            LogOrder::Grid {
                parallel: self.parallel,
            },
        );
        SimOutput {
            m: self.m,
            n: self.n,
            dt: self.sc.dt,
            steps,
            trajectory: self.traj.take(),
            events: self.events.take(),
            summary,
            zeno: None,
        }
    }

    /// Frees the buffers only the steps use, so that they and the summary (allocated
    /// after) are never held at once.
    fn free_working(&mut self) {
        let f64s = [
            &mut self.x,
            &mut self.f,
            &mut self.dtick,
            &mut self.xdot,
            &mut self.u,
            &mut self.e,
            &mut self.edot,
            &mut self.sigma,
            &mut self.sigma_dot,
            &mut self.s_ref,
            &mut self.published,
            &mut self.next_published,
        ];
        for v in f64s {
            *v = Vec::new();
        }
        self.triggers = Vec::new();
        self.decisions = Vec::new();
        self.chunk_logs = Vec::new();
    }

    /// The failure of a stopped run: the recorded columns are moved, nothing is computed.
    fn interrupted(mut self, t: f64, steps_done: usize) -> SimFailure<EventColumns> {
        self.merge_events();
        SimFailure {
            error: SimError::Interrupted { t },
            partial: Box::new(SimOutput {
                m: self.m,
                n: self.n,
                dt: self.sc.dt,
                steps: steps_done,
                trajectory: self.traj.take(),
                events: self.events.take(),
                summary: Summary::default(),
                zeno: None,
            }),
        }
    }

    /// The failure of a run whose step `k` made the state of agent `bad.slot`
    /// non-finite.
    fn diverged(self, bad: &Bad, k: usize) -> SimFailure<EventColumns> {
        let sc = self.sc;
        let central = sc.law != Law::Local;
        let about = blame::about(&*sc.model, sc.m, bad.slot, bad.fault.as_ref(), central);
        let error = SimError::NonFinite {
            agent: bad.slot,
            t: (k + 1) as f64 * sc.dt,
            value: bad.value,
            about,
        };
        self.fail(error, k)
    }

    fn fail(self, error: SimError, steps_done: usize) -> SimFailure<EventColumns> {
        SimFailure {
            error,
            partial: Box::new(self.finish(steps_done)),
        }
    }
}
