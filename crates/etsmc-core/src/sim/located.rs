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
use std::sync::atomic::{AtomicBool, Ordering};
use std::vec;
use std::vec::Vec;

use nalgebra::DVector;

use super::dopri::{Dense, Method, Stepper, initial_step, step_factor};
use super::error::SimError;
use super::events::{Located, OnZeno};
use super::harness::SimFailure;
use super::harness::central::{Solve, central_controls};
use super::kernels::{Published, log_events};
use super::lu::StoppableLu;
use super::probe::{Held, Probe};
use super::record::{EventLog, SimOutput, Summary, Trajectory};
use super::scenario::{Law, Scenario};
use super::stats::{FollowerStats, summarize};
use super::zeno::{ZenoHit, ZenoWatch};
use crate::local::{
    LeaderView, LocalInput, LocalMemory, LocalScratch, local_control, local_signal,
};
use crate::real::{elapsed_reached, norm};
use crate::rule::{Rule, SignalMode};
use crate::trigger::{Decision, Reason};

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

/// Runs a located scenario to its end, a Zeno stop or a failure.
pub(crate) fn run(sc: &Scenario, p: &Located, stop: &AtomicBool) -> Result<SimOutput, SimFailure> {
    let Some(mut r) = Run::new(sc, *p, stop) else {
        return Err(SimFailure {
            error: SimError::Interrupted { t: 0.0 },
            partial: Box::new(empty(sc)),
        });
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
    Ok(r.finish())
}

fn empty(sc: &Scenario) -> SimOutput {
    SimOutput {
        m: sc.m,
        n: sc.followers(),
        dt: sc.dt,
        steps: 0,
        trajectory: None,
        events: None,
        summary: Summary::default(),
        zeno: None,
    }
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
    events: Option<EventLog>,
    stats: Vec<FollowerStats>,
    watch: ZenoWatch,
    zeno: Option<ZenoHit>,
    /// The next grid index to observe, and how many observed ones were in the tail.
    grid: usize,
    tail_count: usize,
}

impl<'a> Run<'a> {
    fn new(sc: &'a Scenario, p: Located, stop: &AtomicBool) -> Option<Self> {
        let lu = match sc.law {
            Law::Local => None,
            _ => Some(StoppableLu::new(sc.graph.h_matrix(), stop)?),
        };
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
        let none = Decision {
            fired: false,
            reason: Reason::None,
            signal: 0.0,
            g: 0.0,
            threshold: 0.0,
        };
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
            events: rec.events.then(|| EventLog::new(m)),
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

    /// The next instant at which a follower's clock runs out after `t` (a periodic
    /// sample, a heartbeat, the end of a dwell time), or the end of the run; `true` when
    /// it is a follower's.
    fn next_clock(&self) -> (f64, bool) {
        let (mut best, mut theirs) = (self.t_end, false);
        for i in 0..self.n {
            let p = self.sc.trigger(i);
            let tl = self.t_last[i];
            let period = match p.rule() {
                Rule::Periodic { h } => *h,
                _ => f64::INFINITY,
            };
            for c in [tl + self.min_eff[i], tl + period, tl + p.max_interval()] {
                if c > self.t && c <= best {
                    theirs |= c == best;
                    if c < best {
                        best = c;
                        theirs = true;
                    }
                }
            }
        }
        (best, theirs)
    }

    /// Whether follower `i`'s crossings are watched from `t` on (not a periodic rule, and
    /// its dwell time is over).
    fn watched(&self, i: usize) -> bool {
        !matches!(self.sc.trigger(i).rule(), Rule::Periodic { .. })
            && elapsed_reached(self.t - self.t_last[i], self.min_eff[i])
    }

    /// One accepted step from `t`, cut at the earliest located event or clock instant;
    /// `true` when the run is at an instant where followers may fire.
    fn step(&mut self) -> Result<bool, SimError> {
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

    /// The error of a step that cannot be taken at `t`: a non-finite state (the first
    /// agent with one), else the step size.
    fn stuck(&self, t: f64, rejected: bool) -> SimError {
        let (m, na) = (self.m, (self.n + 1) * self.m);
        let y1 = &self.stepper.y1;
        if let Some(q) = y1.iter().position(|v| !v.is_finite()) {
            let agent = if q < na { q / m } else { q - na + 1 };
            return SimError::NonFinite {
                agent,
                t,
                value: y1[q],
                about: self.sc.model.describe(agent),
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

    /// Watches every watched follower's `g` on the step's dense output; the earliest
    /// located event in `(t0, t1]`, if any. Leaves `g_prev` at the step's end otherwise.
    fn watch(&mut self, t0: f64, t1: f64) -> Option<f64> {
        let watched: Vec<usize> = (0..self.n).filter(|&i| self.watching[i]).collect();
        if watched.is_empty() {
            return None;
        }
        let mut left = t0;
        for j in 1..=WATCH_POINTS {
            let tj = if j == WATCH_POINTS {
                t1
            } else {
                t0 + (t1 - t0) * (j as f64 / WATCH_POINTS as f64)
            };
            self.g_at(tj);
            self.g_right.copy_from_slice(&self.probe.g);
            let crossed: Vec<usize> = watched
                .iter()
                .copied()
                .filter(|&i| self.g_right[i] >= 0.0)
                .collect();
            if !crossed.is_empty() {
                let mut first = tj;
                for i in crossed {
                    let (ga, gb) = (self.g_prev[i], self.g_right[i]);
                    first = first.min(self.refine(i, (left, ga), (tj, gb)));
                }
                return Some(first);
            }
            core::mem::swap(&mut self.g_prev, &mut self.g_right);
            left = tj;
        }
        None
    }

    /// Every follower's `g` at `t` on the current dense output (into `probe.g`).
    fn g_at(&mut self, t: f64) {
        self.dense.eval(t, &mut self.ytmp);
        let held = held!(self);
        self.probe.eval_g(self.sc, &held, t, &self.ytmp);
    }

    /// Follower `i`'s crossing in `(a, b]` with `g(a) = ga < 0 <= g(b) = gb`: the Illinois
    /// method until the bracket is at most `event_tol` wide; its right end (where
    /// `g >= 0`).
    fn refine(
        &mut self,
        i: usize,
        (mut a, mut ga): (f64, f64),
        (mut b, mut gb): (f64, f64),
    ) -> f64 {
        let tol = self.p.event_tol;
        let mut side = 0;
        let mut iterations = 0;
        while b - a > tol {
            iterations += 1;
            let secant = b - gb * (b - a) / (gb - ga);
            let mut c = if iterations > 60 || !secant.is_finite() {
                0.5 * (a + b)
            } else {
                secant
            };
            // Never on an end, and at least a quarter of the tolerance inside it.
            c = c.clamp(a + 0.25 * tol, b - 0.25 * tol);
            if !(c > a && c < b) {
                break;
            }
            self.g_at(c);
            let gc = self.probe.g[i];
            if gc >= 0.0 {
                (b, gb) = (c, gc);
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            } else {
                (a, ga) = (c, gc);
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            }
        }
        b
    }

    /// The instant at `t`: every follower whose trigger fires (at `init`: all) updates;
    /// under a centralized law from all states now, under `local` from the broadcasts
    /// before the round; rounds repeat (the broadcasts seen at once) until no one else
    /// fires, each follower at most once. Then the gaps restart and the Zeno checks run.
    /// The Zeno finding that ends the run, if any (`regularize` handles its own).
    fn instant(&mut self, init: bool) -> Option<ZenoHit> {
        let (sc, t, m) = (self.sc, self.t, self.m);
        self.fired_now.fill(false);
        let mut hits: Vec<ZenoHit> = Vec::new();
        loop {
            let held = held!(self);
            self.probe.eval(sc, &held, t, &self.y, !init);
            let mut any = false;
            for i in 0..self.n {
                self.decisions[i].fired = false;
                if self.fired_now[i] {
                    continue;
                }
                let p = sc.trigger(i);
                let reason = if init {
                    Reason::Init
                } else {
                    p.reason(t - self.t_last[i], self.probe.g[i], self.min_eff[i])
                };
                if reason == Reason::None {
                    continue;
                }
                let reason = if self.pending_zeno[i] {
                    self.pending_zeno[i] = false;
                    Reason::Zeno
                } else {
                    reason
                };
                let s = &self.probe.s[i * m..(i + 1) * m];
                self.decisions[i] = if init {
                    Decision {
                        fired: true,
                        reason,
                        signal: match p.mode() {
                            SignalMode::Level => norm(s),
                            SignalMode::Gap => 0.0,
                        },
                        g: 0.0,
                        threshold: 0.0,
                    }
                } else {
                    Decision {
                        fired: true,
                        reason,
                        signal: self.probe.signal[i],
                        g: self.probe.g[i],
                        threshold: self.probe.threshold[i],
                    }
                };
                any = true;
            }
            if !any {
                break;
            }
            self.update_controls();
            let step = ((t / sc.dt).floor() as u64).min(sc.steps as u64);
            for i in 0..self.n {
                if self.decisions[i].fired {
                    let st = &self.stats[i];
                    let iet = if st.events == 0 {
                        f64::NAN
                    } else {
                        t - st.last_t
                    };
                    hits.extend(self.watch.event(i, t, iet));
                    self.t_last[i] = t;
                    self.fired_now[i] = true;
                }
            }
            log_events(
                m,
                0,
                (t, step as usize),
                &self.decisions,
                &mut self.stats,
                &self.u,
                self.events.as_mut(),
            );
            if init {
                break;
            }
        }
        // The gaps restart from the signals after all of the instant's broadcasts.
        let held = held!(self);
        self.probe.eval_g(sc, &held, t, &self.y);
        for i in 0..self.n {
            if self.fired_now[i] {
                let r = i * m..(i + 1) * m;
                self.s_ref[r.clone()].copy_from_slice(&self.probe.s[r]);
            }
        }
        let held = held!(self);
        self.probe.eval_g(sc, &held, t, &self.y);
        self.g_prev.copy_from_slice(&self.probe.g);
        for i in 0..self.n {
            self.watching[i] = self.watched(i);
        }
        for i in 0..self.n {
            let periodic = matches!(sc.trigger(i).rule(), Rule::Periodic { .. });
            if self.fired_now[i] && !periodic && self.min_eff[i] == 0.0 && self.g_prev[i] >= 0.0 {
                hits.push(ZenoWatch::continuous(i, t));
            }
        }
        self.refresh_rates();
        hits.sort_by_key(|h| h.agent);
        hits.dedup_by_key(|h| h.agent);
        if self.p.on_zeno == OnZeno::Regularize {
            for h in hits {
                let i = h.agent - 1;
                self.min_eff[i] = self.min_eff[i].max(self.p.zeno_dwell);
                self.pending_zeno[i] = true;
                self.watch.reset(i);
                self.watching[i] = self.watched(i);
            }
            return None;
        }
        hits.first().copied()
    }

    /// New controls (and under `local` broadcasts) of the followers that fire in this
    /// round, from the probe's values at the instant.
    fn update_controls(&mut self) {
        let (sc, m) = (self.sc, self.m);
        let decisions = &self.decisions;
        let fired = |i: usize| decisions[i].fired;
        if sc.law != Law::Local {
            let lu = self.lu.as_ref().expect("centralized laws keep an LU of H");
            let solve = Solve {
                lu,
                rhs: &mut self.rhs,
            };
            central_controls(
                sc,
                m,
                solve,
                &self.probe.sigma,
                &self.probe.f,
                fired,
                &mut self.u,
            );
            return;
        }
        self.next_published.copy_from_slice(&self.published);
        let (x, probe) = (&self.y, &self.probe);
        for i in (0..self.n).filter(|&i| fired(i)) {
            let r = i * m..(i + 1) * m;
            let a = (i + 1) * m..(i + 2) * m;
            let law = sc.local_law(i);
            let leader = (law.pin() > 0.0).then_some(LeaderView {
                x0: &x[..m],
                v0: &probe.f[..m],
            });
            let input = LocalInput {
                t: self.t,
                x: &x[a.clone()],
                xdot: &probe.xdot[a.clone()],
                alpha: &sc.offsets[r.clone()],
                leader,
                init: false,
                time_threshold: None,
            };
            let (sg, rest) = self.local_scratch.split_at_mut(m);
            let (sgd, rest) = rest.split_at_mut(m);
            let (s, rest) = rest.split_at_mut(m);
            let (sd, rest) = rest.split_at_mut(m);
            let (rv, rx) = rest.split_at_mut(m);
            let mut scratch = LocalScratch {
                sigma: sg,
                sigma_dot: sgd,
                s,
                s_dot: sd,
                ref_v: rv,
                ref_x: rx,
            };
            let nbrs = Published {
                sc,
                i,
                b: &self.published,
            };
            local_signal(&law, &mut scratch, &nbrs, &input);
            let (bx, bv) = self.next_published[2 * m * i..2 * m * (i + 1)].split_at_mut(m);
            let mut unused = [0.0; 0];
            let mem = LocalMemory {
                u: &mut self.u[r],
                s_ref: &mut unused,
                bx,
                bv,
            };
            let f_i = &probe.f[a];
            local_control(&law, mem, &mut scratch, &input, |_, _, out| {
                out.copy_from_slice(f_i)
            });
        }
        core::mem::swap(&mut self.published, &mut self.next_published);
    }

    /// Observes (and records, every `record_every`) the grid times `k dt` before
    /// `t_stop` (`inclusive`: up to it), from the step's dense output or, at `t`, the
    /// state now.
    fn grid_until(&mut self, t_stop: f64, inclusive: bool) {
        let sc = self.sc;
        let (m, n) = (self.m, self.n);
        while self.grid <= sc.steps {
            let k = self.grid;
            let tg = k as f64 * sc.dt;
            if tg > t_stop || (tg == t_stop && !inclusive) {
                break;
            }
            if tg == self.t {
                self.ytmp.copy_from_slice(&self.y);
            } else {
                self.dense.eval(tg, &mut self.ytmp);
            }
            let tail = 2 * k >= sc.steps;
            self.tail_count += tail as usize;
            let x = &self.ytmp;
            let e = &mut self.local_scratch[..m];
            for i in 0..n {
                for c in 0..m {
                    e[c] = x[(i + 1) * m + c] - x[c] - sc.offsets[i * m + c];
                }
                self.stats[i].observe(k, norm(e), tail, sc.settle_tol);
            }
            if self.traj.is_some() && k.is_multiple_of(sc.recording.every) {
                let held = held!(self);
                self.probe.eval_g(sc, &held, tg, &self.ytmp);
                self.record(tg);
            }
            self.grid += 1;
        }
    }

    fn record(&mut self, t: f64) {
        let (m, n) = (self.m, self.n);
        let Some(tr) = self.traj.as_mut() else {
            return;
        };
        tr.t.extend(core::iter::repeat_n(t, n + 1));
        tr.agent.extend(0..=n as u32);
        for c in 0..m {
            tr.x[c].extend((0..=n).map(|a| self.ytmp[a * m + c]));
            let followers = [
                (&mut tr.e[c], &self.probe.e),
                (&mut tr.sigma[c], &self.probe.sigma),
                (&mut tr.u[c], &self.u),
            ];
            for (col, src) in followers {
                col.push(f64::NAN);
                col.extend((0..n).map(|i| src[i * m + c]));
            }
        }
    }

    /// Grid steps completed: the last observed grid index.
    fn steps_done(&self) -> usize {
        self.grid.saturating_sub(1)
    }

    fn output(&mut self, summary: Summary) -> SimOutput {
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

    fn finish(mut self) -> SimOutput {
        let summary = summarize(
            &self.stats,
            self.events.as_ref(),
            self.steps_done(),
            self.tail_count,
            self.sc.dt,
        );
        self.output(summary)
    }

    fn fail(self, error: SimError) -> SimFailure {
        SimFailure {
            error,
            partial: Box::new(self.finish()),
        }
    }
}
