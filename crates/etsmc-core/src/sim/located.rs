//! Located runs (`simulation.events = "located"`; README, "Sampled or located events"):
//! the closed loop integrated with a dense output between events, every follower's
//! trigger function watched along every accepted step, the earliest crossing located
//! within `event_tol` and the integration restarted there.
//!
//! One step: an accepted step of the integrator ([`Stepper`]) from `t0` to `t1` (at most
//! `dt`, cut at the next clock instant: a periodic sample, a heartbeat, the end of a
//! dwell time, or the end of the run); on its dense output every watched follower's `g`
//! at [`WATCH_POINTS`] equally spaced points (so a crossing up and down again between two
//! step ends is found when it spans one of them); in the first sub-interval where some
//! `g` becomes `>= 0`, the crossing of each such follower refined by the Illinois method
//! to a bracket of width `event_tol`; the step cut at the earliest right end `t*`, where
//! the instant (fire, update, cascade, Zeno checks) happens. Sequential and
//! deterministic: the same events for any thread count.

use std::boxed::Box;
use std::format;
use std::sync::atomic::{AtomicBool, Ordering};
use std::vec;
use std::vec::Vec;

use nalgebra::DVector;

use super::blame;
use super::dopri::{Dense, Method, Stepper, initial_step, step_factor};
use super::error::SimError;
use super::event_columns::EventColumns;
use super::events::{Located, OnZeno};
use super::failure::{SimFailure, stopped_at_start};
use super::lu::StoppableLu;
use super::probe::{Held, Probe};
use super::record::{SimOutput, Summary, Trajectory};
use super::scenario::{Law, Scenario};
use super::stats::{FollowerStats, LogOrder, summarize};
use super::zeno::{ZenoHit, ZenoWatch};
use crate::real::norm;
use crate::rule::Rule;
use crate::trigger::Decision;

/// Equal sub-intervals of every accepted step on whose ends every watched follower's `g`
/// is evaluated before a crossing is refined (15 interior points and the step's end).
pub const WATCH_POINTS: usize = 16;

/// Rejected steps in a row after which a located run gives up.
const MAX_REJECTS: usize = 1_000_000;

/// The [`Held`] view of a [`Run`]'s fields (a macro, so that the probe and the stepper
/// can be borrowed mutably beside it).
macro_rules! held {
    ($r:expr) => {
        Held {
            u: &$r.u,
            s_ref: &$r.s_ref,
            published: &$r.published,
            t_last: &$r.t_last,
        }
    };
}

#[path = "located/grid.rs"]
mod grid;
#[path = "located/instant.rs"]
mod instant;
#[path = "located/watch.rs"]
mod watch;

/// Runs a located scenario to its end, a Zeno stop or a failure.
pub(crate) fn run(
    sc: &Scenario,
    p: &Located,
    stop: &AtomicBool,
) -> Result<SimOutput<EventColumns>, SimFailure<EventColumns>> {
    let Some(mut r) = Run::new(sc, *p, stop) else {
        return Err(stopped_at_start(sc));
    };
    let mut hit = r.instant(true);
    r.grid_until(0.0, true);
    loop {
        if let Some(h) = hit {
            match p.on_zeno {
                OnZeno::Stop => {
                    r.zeno = Some(h);
                    break;
                }
                _ => {
                    let error = SimError::Zeno {
                        agent: h.agent,
                        t: h.t,
                        t_zeno: h.t_zeno,
                    };
                    return Err(r.fail(error));
                }
            }
        }
        if r.t >= r.t_end {
            r.grid_until(r.t_end, true);
            break;
        }
        if stop.load(Ordering::Relaxed) {
            let t = r.t;
            return Err(SimFailure {
                error: SimError::Interrupted { t },
                partial: Box::new(r.output(Summary::default())),
            });
        }
        hit = match r.step() {
            Ok(true) => r.instant(false),
            Ok(false) => None,
            Err(e) => return Err(r.fail(e)),
        };
    }
    // The last step's events too: a log whose k saturated is refused, never returned.
    if let Err(e) = r.check_log_counts() {
        return Err(r.fail(e));
    }
    Ok(r.finish())
}

/// The state of one located run.
struct Run<'a> {
    sc: &'a Scenario,
    p: Located,
    m: usize,
    n: usize,
    t: f64,
    t_end: f64,
    /// States (leader first), then one `eta` per follower.
    y: Vec<f64>,
    /// `F(t, y)` under the held controls.
    fy: Vec<f64>,
    u: Vec<f64>,
    s_ref: Vec<f64>,
    t_last: Vec<f64>,
    /// The dwell time in force (the trigger's, or `zeno_dwell` after a Zeno finding).
    min_eff: Vec<f64>,
    /// The next event gets the reason `zeno`.
    pending_zeno: Vec<bool>,
    published: Vec<f64>,
    next_published: Vec<f64>,
    lu: Option<StoppableLu>,
    rhs: DVector<f64>,
    probe: Probe,
    stepper: Stepper,
    dense: Dense,
    ytmp: Vec<f64>,
    /// `g` of every follower at `t` (the left end of the next step's watch).
    g_prev: Vec<f64>,
    /// Whose crossings the steps watch: set at each instant, where `g_prev` is computed
    /// (not a periodic rule, and its dwell time over). Between instants it cannot change:
    /// every dwell time ends at a clock instant.
    watching: Vec<bool>,
    g_right: Vec<f64>,
    /// The next step size (dopri5).
    h: f64,
    decisions: Vec<Decision<f64>>,
    fired_now: Vec<bool>,
    /// Scratch of the local law's update (6 m values).
    local_scratch: Vec<f64>,
    traj: Option<Trajectory>,
    events: Option<EventColumns>,
    stats: Vec<FollowerStats>,
    watch: ZenoWatch,
    zeno: Option<ZenoHit>,
    /// The next grid index to observe, and how many observed ones were in the tail.
    grid: usize,
    tail_count: usize,
}

impl<'a> Run<'a> {
    fn new(sc: &'a Scenario, p: Located, stop: &AtomicBool) -> Option<Self> {
        let lu = StoppableLu::of_law(sc, stop).ok()?;
        let (m, n) = (sc.m, sc.followers());
        let mut y = sc.x0.clone();
        y.extend((0..n).map(|i| match sc.trigger(i).rule() {
            Rule::Dynamic { eta0, .. } => *eta0,
            _ => 0.0,
        }));
        let mut published = vec![0.0; 2 * n * m];
        for i in 0..n {
            for c in 0..m {
                published[2 * m * i + c] = sc.x0[(i + 1) * m + c] - sc.offsets[i * m + c];
            }
        }
        let rec = sc.recording;
        let none = Decision::none();
        Some(Run {
            sc,
            p,
            m,
            n,
            t: 0.0,
            t_end: sc.steps as f64 * sc.dt,
            fy: vec![0.0; y.len()],
            ytmp: vec![0.0; y.len()],
            stepper: Stepper::new(p.method, y.len()),
            dense: Dense::new(y.len()),
            y,
            u: vec![0.0; n * m],
            s_ref: vec![0.0; n * m],
            t_last: vec![0.0; n],
            min_eff: (0..n).map(|i| sc.trigger(i).min_interval()).collect(),
            pending_zeno: vec![false; n],
            next_published: published.clone(),
            published,
            lu,
            rhs: DVector::zeros(n),
            probe: Probe::new(sc),
            g_prev: vec![0.0; n],
            watching: vec![false; n],
            g_right: vec![0.0; n],
            h: 0.0,
            decisions: vec![none; n],
            fired_now: vec![false; n],
            local_scratch: vec![0.0; 6 * m],
            traj: rec.trajectory.then(|| {
                let rows = (sc.steps / rec.every + 1) * (n + 1);
                Trajectory::new(m, rows)
            }),
            events: rec.events.then(|| EventColumns::new(m, true)),
            stats: vec![FollowerStats::default(); n],
            watch: ZenoWatch::new(n, p.zeno_count, p.zeno_tol),
            zeno: None,
            grid: 0,
            tail_count: 0,
        })
        .map(|mut r| {
            r.refresh_rates();
            r
        })
    }

    /// `fy = F(t, y)` under the controls held now.
    fn refresh_rates(&mut self) {
        let held = held!(self);
        self.probe
            .rhs(self.sc, &held, self.t, &self.y, &mut self.fy);
    }

    /// One accepted step from `t`, cut at the earliest located event or clock instant;
    /// `true` when the run is at an instant where followers may fire.
    fn step(&mut self) -> Result<bool, SimError> {
        self.check_log_counts()?;
        let sc = self.sc;
        let t0 = self.t;
        let (clock, theirs) = self.next_clock();
        let hmin = 1e-14 * t0.abs().max(1.0);
        if clock - t0 <= hmin {
            // Two clocks closer than the smallest step: one instant.
            self.t = clock;
            return Ok(theirs);
        }
        let tol = (self.p.rtol, self.p.atol);
        if self.h <= 0.0 {
            let held = held!(self);
            let probe = &mut self.probe;
            let mut field = |t: f64, y: &[f64], dy: &mut [f64]| probe.rhs(sc, &held, t, y, dy);
            self.h = match self.p.method {
                Method::Rk4 => sc.dt,
                Method::Dopri5 => initial_step(&mut field, t0, &self.y, &self.fy, tol, sc.dt),
            };
        }
        let mut rejects = 0;
        let t1 = loop {
            let h = match self.p.method {
                Method::Rk4 => sc.dt,
                Method::Dopri5 => self.h.min(sc.dt),
            };
            let t1 = if t0 + h >= clock { clock } else { t0 + h };
            let held = held!(self);
            let probe = &mut self.probe;
            let mut field = |t: f64, y: &[f64], dy: &mut [f64]| probe.rhs(sc, &held, t, y, dy);
            let err = self
                .stepper
                .attempt(&mut field, (t0, t1), &self.y, &self.fy, tol);
            if err <= 1.0 {
                if self.p.method == Method::Dopri5 {
                    self.h = (t1 - t0).max(self.h.min(sc.dt)) * step_factor(err, rejects > 0);
                }
                break t1;
            }
            rejects += 1;
            self.h = (t1 - t0)
                * if err.is_nan() {
                    0.2
                } else {
                    step_factor(err, true)
                };
            if self.p.method == Method::Rk4 || self.h < hmin || rejects > MAX_REJECTS {
                return Err(self.stuck(t0, rejects > MAX_REJECTS));
            }
        };
        self.stepper
            .dense((t0, t1), &self.y, &self.fy, &mut self.dense);
        let located = self.watch(t0, t1);
        let t_stop = located.unwrap_or(t1);
        self.grid_until(t_stop, false);
        for i in 0..self.n {
            let u = &self.u[i * self.m..(i + 1) * self.m];
            self.stats[i].effort += norm(u) * (t_stop - t0);
        }
        self.t = t_stop;
        match located {
            Some(ts) => {
                self.dense.eval(ts, &mut self.y);
                Ok(true)
            }
            None => {
                self.y.copy_from_slice(&self.stepper.y1);
                self.fy.copy_from_slice(&self.stepper.f1);
                Ok(theirs && t1 == clock)
            }
        }
    }

    /// Refuses to go on once a follower's event index no longer fits the log's u32 `k`
    /// column (it would have saturated at `u32::MAX`: never silently).
    fn check_log_counts(&self) -> Result<(), SimError> {
        if self.events.is_none() {
            return Ok(());
        }
        let most = u64::from(u32::MAX) + 1;
        match self.stats.iter().position(|s| s.events > most) {
            None => Ok(()),
            Some(i) => Err(SimError::config(
                "simulation.record",
                format!(
                    "follower {} had more than {most} events, more than the event log's k column (u32) holds; use record = \"summary\"",
                    i + 1
                ),
            )),
        }
    }

    /// The error of a step that cannot be taken at `t`: a non-finite state (the first
    /// agent with one whose own expressions fail at `t` from its finite state there, else
    /// the first agent with one), else the step size.
    fn stuck(&self, t: f64, rejected: bool) -> SimError {
        let (m, na) = (self.m, (self.n + 1) * self.m);
        let y1 = &self.stepper.y1;
        if let Some(q) = y1.iter().position(|v| !v.is_finite()) {
            let model = &*self.sc.model;
            let agent_of = |q: usize| if q < na { q / m } else { q - na + 1 };
            let mut failed: Vec<usize> = y1
                .iter()
                .enumerate()
                .filter(|(_, v)| !v.is_finite())
                .map(|(q, _)| agent_of(q))
                .collect();
            failed.sort_unstable();
            failed.dedup();
            let own = failed.iter().find_map(|&a| {
                let x = &self.y[a * m..(a + 1) * m];
                blame::fault_at(model, a, t, x).map(|f| (a, f))
            });
            let (agent, fault) = match own {
                Some((a, f)) => (a, Some(f)),
                None => (agent_of(q), None),
            };
            let value = match y1[agent * m..(agent + 1) * m]
                .iter()
                .find(|v| !v.is_finite())
            {
                Some(&v) => v,
                None => y1[q],
            };
            let central = self.sc.law != Law::Local;
            return SimError::NonFinite {
                agent,
                t,
                value,
                about: blame::about(model, m, agent, fault.as_ref(), central),
            };
        }
        let scaled =
            |q: usize| (y1[q] - self.y[q]).abs() / (self.p.atol + self.p.rtol * self.y[q].abs());
        let q = (0..na)
            .max_by(|&a, &b| scaled(a).total_cmp(&scaled(b)))
            .unwrap_or(0);
        SimError::StepSize {
            agent: q / m,
            t,
            h: self.h,
            rejected,
        }
    }

    /// Grid steps completed: the last observed grid index.
    fn steps_done(&self) -> usize {
        self.grid.saturating_sub(1)
    }

    fn output(&mut self, summary: Summary) -> SimOutput<EventColumns> {
        SimOutput {
            m: self.m,
            n: self.n,
            dt: self.sc.dt,
            steps: self.steps_done(),
            trajectory: self.traj.take(),
            events: self.events.take(),
            summary,
            zeno: self.zeno,
        }
    }

    fn finish(mut self) -> SimOutput<EventColumns> {
        let summary = summarize(
            &self.stats,
            self.events.as_ref(),
            self.steps_done(),
            self.tail_count,
            self.sc.dt,
            LogOrder::Any,
        );
        self.output(summary)
    }

    fn fail(self, error: SimError) -> SimFailure<EventColumns> {
        SimFailure {
            error,
            partial: Box::new(self.finish()),
        }
    }
}
