//! The reference simulation of SPEC section 5: fixed-step RK4 on `t_k = k dt`, controls
//! held over each step, all triggers evaluated on the same post-step state, all firing
//! agents updated together.

use std::boxed::Box;
use std::vec;
use std::vec::Vec;

use nalgebra::{DVector, Dyn, LU};

use super::error::SimError;
use super::record::{EventLog, SimOutput, Summary, Trajectory};
use super::scenario::{Law, Scenario};
use crate::local::{LeaderView, LocalInput, LocalMemory, LocalScratch, Neighbourhood, local_tick};
use crate::real::norm;
use crate::rule::SignalKind;
use crate::trigger::{Decision, Reason, Trigger};

/// A run that stopped early: the error and everything computed up to it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimFailure {
    /// Why it stopped.
    pub error: SimError,
    /// The result up to the last completed step.
    pub partial: Box<SimOutput>,
}

/// The stop callback of [`run_with`] is polled about every `POLL_WORK` agent-steps
/// (every step for 4096 agents or more), so it is called often enough for a quick
/// Ctrl-C and rarely enough to cost nothing; the callback limits itself by wall time.
pub const POLL_WORK: usize = 4096;

/// Runs the scenario to the end.
pub fn run(scenario: &Scenario) -> Result<SimOutput, SimFailure> {
    run_with(scenario, &mut || false)
}

/// Runs the scenario, polling `stop` every `max(1, POLL_WORK / (N + 1))` steps;
/// `stop() == true` ends the run with [`SimError::Interrupted`] and the partial result.
pub fn run_with(
    scenario: &Scenario,
    stop: &mut dyn FnMut() -> bool,
) -> Result<SimOutput, SimFailure> {
    let mut r = Runner::new(scenario);
    let poll = (POLL_WORK / (scenario.graph.len() + 1)).max(1);
    r.tick(0, true);
    for k in 0..scenario.steps {
        if k > 0 && k.is_multiple_of(poll) && stop() {
            let t = k as f64 * scenario.dt;
            return Err(r.fail(SimError::Interrupted { t }, k));
        }
        r.rk4(k);
        if let Some((agent, value)) = r.non_finite() {
            let t = (k + 1) as f64 * scenario.dt;
            return Err(r.fail(SimError::NonFinite { agent, t, value }, k));
        }
        r.tick(k + 1, false);
    }
    Ok(r.finish(scenario.steps))
}

/// In-neighbour broadcasts of one follower, read from the harness's published table.
struct Published<'a> {
    sc: &'a Scenario,
    i: usize,
    bx: &'a [f64],
    bv: &'a [f64],
}

impl Neighbourhood<f64> for Published<'_> {
    #[inline]
    fn for_each_neighbour(&self, mut f: impl FnMut(f64, &[f64], &[f64])) {
        let m = self.sc.m;
        for (j, a) in self.sc.graph.neighbours(self.i) {
            f(
                a,
                &self.bx[j * m..(j + 1) * m],
                &self.bv[j * m..(j + 1) * m],
            );
        }
    }
}

struct Runner<'a> {
    sc: &'a Scenario,
    m: usize,
    n: usize,
    cache: Vec<f64>,
    /// States, leader first: (N + 1) m.
    x: Vec<f64>,
    stage: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    /// Nominal drift at the current tick (leader: v0(t, x0)).
    f: Vec<f64>,
    /// True right-hand side at the current tick under the control held before it.
    xdot: Vec<f64>,
    /// Disturbances at the current tick.
    dtick: Vec<f64>,
    /// Held controls of the followers: N m.
    u: Vec<f64>,
    /// Tracking errors and their rates: N m.
    e: Vec<f64>,
    edot: Vec<f64>,
    /// The sliding variable the law uses and its rate: N m.
    sigma: Vec<f64>,
    sigma_dot: Vec<f64>,
    s_ref: Vec<f64>,
    triggers: Vec<Trigger<f64>>,
    decisions: Vec<Decision<f64>>,
    /// Local law: published broadcasts (seen by neighbours) and own pending ones.
    pub_x: Vec<f64>,
    pub_v: Vec<f64>,
    own_x: Vec<f64>,
    own_v: Vec<f64>,
    scratch: Vec<f64>,
    dist: Vec<f64>,
    /// Centralized laws: LU of H and the right-hand side.
    lu: Option<LU<f64, Dyn, Dyn>>,
    rhs: DVector<f64>,
    traj: Option<Trajectory>,
    events: Option<EventLog>,
    acc: Acc,
}

/// Running per-follower statistics.
struct Acc {
    events: Vec<u64>,
    last_t: Vec<f64>,
    iet_min: Vec<f64>,
    iet_max: Vec<f64>,
    last_violation: Vec<Option<usize>>,
    sum_e2: Vec<f64>,
    sum_e2_tail: Vec<f64>,
    tail_count: usize,
    effort: Vec<f64>,
    final_error: Vec<f64>,
}

impl<'a> Runner<'a> {
    fn new(sc: &'a Scenario) -> Self {
        let m = sc.m;
        let n = sc.graph.len();
        let na = (n + 1) * m;
        let nf = n * m;
        let rec = sc.recording;
        let traj = rec.trajectory.then(|| {
            let rows = (sc.steps / rec.every + 1) * (n + 1);
            Trajectory::new(m, rows)
        });
        let events = rec.events.then(|| EventLog::new(m));
        let lu = (sc.law != Law::Local).then(|| sc.graph.h_matrix().lu());
        let mut pub_x = vec![0.0; nf];
        for i in 0..n {
            for c in 0..m {
                pub_x[i * m + c] = sc.x0[(i + 1) * m + c] - sc.offsets[i * m + c];
            }
        }
        Runner {
            sc,
            m,
            n,
            cache: vec![0.0; sc.model.cache_len()],
            x: sc.x0.clone(),
            stage: vec![0.0; na],
            k1: vec![0.0; na],
            k2: vec![0.0; na],
            k3: vec![0.0; na],
            k4: vec![0.0; na],
            f: vec![0.0; na],
            xdot: vec![0.0; na],
            dtick: vec![0.0; na],
            u: vec![0.0; nf],
            e: vec![0.0; nf],
            edot: vec![0.0; nf],
            sigma: vec![0.0; nf],
            sigma_dot: vec![0.0; nf],
            s_ref: vec![0.0; nf],
            triggers: sc.triggers.iter().map(|p| Trigger::new(*p)).collect(),
            decisions: vec![
                Decision {
                    fired: false,
                    reason: Reason::None,
                    signal: 0.0,
                    g: 0.0,
                    threshold: 0.0,
                };
                n
            ],
            own_x: pub_x.clone(),
            own_v: vec![0.0; nf],
            pub_x,
            pub_v: vec![0.0; nf],
            scratch: vec![0.0; 6 * m],
            dist: vec![0.0; m],
            lu,
            rhs: DVector::zeros(n),
            traj,
            events,
            acc: Acc {
                events: vec![0; n],
                last_t: vec![0.0; n],
                iet_min: vec![f64::INFINITY; n],
                iet_max: vec![f64::NEG_INFINITY; n],
                last_violation: vec![None; n],
                sum_e2: vec![0.0; n],
                sum_e2_tail: vec![0.0; n],
                tail_count: 0,
                effort: vec![0.0; n],
                final_error: vec![f64::NAN; n],
            },
        }
    }

    /// Evaluates the right-hand side at `t`. For [`Stage::Tick`] the nominal drift goes to
    /// `f` and the true rate (disturbance and held control added) to `xdot`; for the RK4
    /// stages the true rate of the stage state goes to `k2`, `k3` or `k4`.
    fn rhs(&mut self, t: f64, which: Stage) {
        let m = self.m;
        let model = &*self.sc.model;
        model.prepare(t, &mut self.cache);
        let (state, drift, mut rate): (&[f64], &mut [f64], Option<&mut [f64]>) = match which {
            Stage::Tick => (&self.x, &mut self.f, Some(&mut self.xdot)),
            Stage::K2 => (&self.stage, &mut self.k2, None),
            Stage::K3 => (&self.stage, &mut self.k3, None),
            Stage::K4 => (&self.stage, &mut self.k4, None),
        };
        let dist = &mut self.dist[..];
        let tick = which == Stage::Tick;
        for a in 0..=self.n {
            let r = a * m..(a + 1) * m;
            model.drift(a, t, &state[r.clone()], &self.cache, &mut drift[r.clone()]);
            let target: &mut [f64] = match rate.as_deref_mut() {
                Some(xd) => {
                    xd[r.clone()].copy_from_slice(&drift[r.clone()]);
                    &mut xd[r.clone()]
                }
                None => &mut drift[r.clone()],
            };
            if model.is_disturbed(a) {
                model.disturbance(a, t, &self.cache, dist);
                for c in 0..m {
                    target[c] += dist[c];
                }
                if tick {
                    self.dtick[r.clone()].copy_from_slice(dist);
                }
            }
            if a > 0 {
                let u = &self.u[(a - 1) * m..a * m];
                for c in 0..m {
                    target[c] += u[c];
                }
            }
        }
    }

    /// One RK4 step from `t_k` to `t_{k+1}`. The first stage reuses the drift and the
    /// disturbances evaluated at the tick, with the control as updated there.
    fn rk4(&mut self, k: usize) {
        let dt = self.sc.dt;
        let t = k as f64 * dt;
        let h2 = 0.5 * dt;
        let m = self.m;
        for q in 0..self.x.len() {
            self.k1[q] = self.f[q] + self.dtick[q];
        }
        for q in m..self.x.len() {
            self.k1[q] += self.u[q - m];
        }
        for q in 0..self.x.len() {
            self.stage[q] = self.x[q] + h2 * self.k1[q];
        }
        self.rhs(t + h2, Stage::K2);
        for q in 0..self.x.len() {
            self.stage[q] = self.x[q] + h2 * self.k2[q];
        }
        self.rhs(t + h2, Stage::K3);
        for q in 0..self.x.len() {
            self.stage[q] = self.x[q] + dt * self.k3[q];
        }
        self.rhs((k + 1) as f64 * dt, Stage::K4);
        let w = dt / 6.0;
        for q in 0..self.x.len() {
            self.x[q] += w * (self.k1[q] + 2.0 * (self.k2[q] + self.k3[q]) + self.k4[q]);
        }
    }

    fn non_finite(&self) -> Option<(usize, f64)> {
        self.x
            .iter()
            .position(|v| !v.is_finite())
            .map(|q| (q / self.m, self.x[q]))
    }

    /// Everything that happens at grid time `t_k`: rates, signals, triggers, control
    /// updates, events, recording and statistics.
    fn tick(&mut self, k: usize, init: bool) {
        let t = k as f64 * self.sc.dt;
        // Effort of the control held over the step that just ended.
        if !init {
            for i in 0..self.n {
                self.acc.effort[i] += norm(&self.u[i * self.m..(i + 1) * self.m]) * self.sc.dt;
            }
        }
        self.rhs(t, Stage::Tick);
        self.errors();
        match self.sc.law {
            Law::Local => self.local_update(t, init),
            Law::Paper | Law::Cancel => self.central_update(t, init),
        }
        self.log_events(t);
        if self.traj.is_some() && k.is_multiple_of(self.sc.recording.every) {
            self.record(t);
        }
        self.accumulate(k);
    }

    /// Tracking errors and their rates; for the centralized laws also `sigma = H e`.
    fn errors(&mut self) {
        let m = self.m;
        for i in 0..self.n {
            for c in 0..m {
                let q = i * m + c;
                let a = (i + 1) * m + c;
                self.e[q] = self.x[a] - self.x[c] - self.sc.offsets[q];
                self.edot[q] = self.xdot[a] - self.xdot[c];
            }
        }
        if self.sc.law == Law::Local {
            return;
        }
        let g = &self.sc.graph;
        for i in 0..self.n {
            let w = g.in_degree()[i] + g.pinning()[i];
            for c in 0..m {
                let q = i * m + c;
                let mut s = w * self.e[q];
                let mut sd = w * self.edot[q];
                for (j, a) in g.neighbours(i) {
                    s -= a * self.e[j * m + c];
                    sd -= a * self.edot[j * m + c];
                }
                self.sigma[q] = s;
                self.sigma_dot[q] = sd;
            }
        }
    }

    fn central_update(&mut self, t: f64, init: bool) {
        let m = self.m;
        let mut any = false;
        for i in 0..self.n {
            let r = i * m..(i + 1) * m;
            let (s, sd) = match self.sc.triggers[i].signal() {
                SignalKind::Tracking => (&self.e[r.clone()], &self.edot[r.clone()]),
                SignalKind::Sigma => (&self.sigma[r.clone()], &self.sigma_dot[r.clone()]),
            };
            let d = if init {
                self.triggers[i].init(t, s)
            } else {
                self.triggers[i].step(t, s, sd, &self.s_ref[r.clone()])
            };
            if d.fired {
                self.s_ref[r].copy_from_slice(s);
                any = true;
            }
            self.decisions[i] = d;
        }
        if !any {
            return;
        }
        let lu = self.lu.as_ref().expect("centralized laws keep an LU of H");
        let reaching = self.sc.reaching;
        for c in 0..m {
            let v0 = self.f[c];
            for i in 0..self.n {
                let q = i * m + c;
                let r = reaching.scalar(self.sigma[q]);
                self.rhs[i] = match self.sc.law {
                    Law::Paper => r + self.f[(i + 1) * m + c] - v0,
                    _ => r,
                };
            }
            // H is nonsingular (checked when the scenario was built), so the solve succeeds.
            let y = lu
                .solve(&self.rhs)
                .unwrap_or_else(|| DVector::from_element(self.n, f64::NAN));
            for i in 0..self.n {
                if self.decisions[i].fired {
                    let q = i * m + c;
                    self.u[q] = match self.sc.law {
                        Law::Paper => -y[i],
                        _ => -self.f[(i + 1) * m + c] + v0 - y[i],
                    };
                }
            }
        }
    }

    fn local_update(&mut self, t: f64, init: bool) {
        let m = self.m;
        let sc = self.sc;
        let (x0, v0) = (&self.x[..m], &self.f[..m]);
        let (sg, rest) = self.scratch.split_at_mut(m);
        let (sgd, rest) = rest.split_at_mut(m);
        let (s, rest) = rest.split_at_mut(m);
        let (sd, rest) = rest.split_at_mut(m);
        let (rv, rx) = rest.split_at_mut(m);
        for i in 0..self.n {
            let r = i * m..(i + 1) * m;
            let a = (i + 1) * m..(i + 2) * m;
            let law = &sc.locals[i];
            let leader = (law.pin() > 0.0).then_some(LeaderView { x0, v0 });
            let f_i = &self.f[a.clone()];
            let d = local_tick(
                law,
                &mut self.triggers[i],
                LocalMemory {
                    u: &mut self.u[r.clone()],
                    s_ref: &mut self.s_ref[r.clone()],
                    bx: &mut self.own_x[r.clone()],
                    bv: &mut self.own_v[r.clone()],
                },
                LocalScratch {
                    sigma: sg,
                    sigma_dot: sgd,
                    s,
                    s_dot: sd,
                    ref_v: rv,
                    ref_x: rx,
                },
                &Published {
                    sc,
                    i,
                    bx: &self.pub_x,
                    bv: &self.pub_v,
                },
                LocalInput {
                    t,
                    x: &self.x[a.clone()],
                    xdot: &self.xdot[a],
                    alpha: &sc.offsets[r.clone()],
                    leader,
                    init,
                },
                |_, _, out| out.copy_from_slice(f_i),
            );
            self.sigma[r.clone()].copy_from_slice(sg);
            self.sigma_dot[r].copy_from_slice(sgd);
            self.decisions[i] = d;
        }
        // New broadcasts become visible from the next step on.
        for i in 0..self.n {
            if self.decisions[i].fired {
                let r = i * m..(i + 1) * m;
                self.pub_x[r.clone()].copy_from_slice(&self.own_x[r.clone()]);
                self.pub_v[r.clone()].copy_from_slice(&self.own_v[r]);
            }
        }
    }

    fn log_events(&mut self, t: f64) {
        let m = self.m;
        for i in 0..self.n {
            let d = self.decisions[i];
            if !d.fired {
                continue;
            }
            let k = self.acc.events[i];
            let iet = if k == 0 {
                f64::NAN
            } else {
                t - self.acc.last_t[i]
            };
            if k > 0 {
                self.acc.iet_min[i] = self.acc.iet_min[i].min(iet);
                self.acc.iet_max[i] = self.acc.iet_max[i].max(iet);
            }
            self.acc.events[i] += 1;
            self.acc.last_t[i] = t;
            if let Some(ev) = self.events.as_mut() {
                ev.agent.push((i + 1) as u32);
                ev.k.push(k as u32);
                ev.t.push(t);
                ev.iet.push(iet);
                ev.reason.push(d.reason);
                ev.s.push(d.signal);
                ev.g.push(d.g);
                for c in 0..m {
                    ev.u[c].push(self.u[i * m + c]);
                }
            }
        }
    }

    fn record(&mut self, t: f64) {
        let m = self.m;
        let Some(tr) = self.traj.as_mut() else {
            return;
        };
        for a in 0..=self.n {
            tr.t.push(t);
            tr.agent.push(a as u32);
            for c in 0..m {
                tr.x[c].push(self.x[a * m + c]);
                if a == 0 {
                    tr.e[c].push(f64::NAN);
                    tr.sigma[c].push(f64::NAN);
                    tr.u[c].push(f64::NAN);
                } else {
                    let q = (a - 1) * m + c;
                    tr.e[c].push(self.e[q]);
                    tr.sigma[c].push(self.sigma[q]);
                    tr.u[c].push(self.u[q]);
                }
            }
        }
    }

    fn accumulate(&mut self, k: usize) {
        let m = self.m;
        let tail = 2 * k >= self.sc.steps;
        if tail {
            self.acc.tail_count += 1;
        }
        for i in 0..self.n {
            let err = norm(&self.e[i * m..(i + 1) * m]);
            self.acc.sum_e2[i] += err * err;
            if tail {
                self.acc.sum_e2_tail[i] += err * err;
            }
            if err > self.sc.settle_tol || err.is_nan() {
                self.acc.last_violation[i] = Some(k);
            }
            self.acc.final_error[i] = err;
        }
    }

    fn summary(&self, steps: usize) -> Summary {
        let n = self.n;
        let dt = self.sc.dt;
        let ticks = (steps + 1) as f64;
        let mut iets: Vec<Vec<f64>> = vec![Vec::new(); n];
        if let Some(ev) = &self.events {
            for (q, &a) in ev.agent.iter().enumerate() {
                if ev.k[q] > 0 {
                    iets[a as usize - 1].push(ev.iet[q]);
                }
            }
        }
        let mut s = Summary::default();
        for i in 0..n {
            let ev = self.acc.events[i];
            s.agent.push((i + 1) as u32);
            s.events.push(ev);
            s.events_per_step.push(if steps == 0 {
                f64::NAN
            } else {
                (ev.saturating_sub(1)) as f64 / steps as f64
            });
            let (lo, hi) = if ev >= 2 {
                (self.acc.iet_min[i], self.acc.iet_max[i])
            } else {
                (f64::NAN, f64::NAN)
            };
            s.iet_min.push(lo);
            s.iet_max.push(hi);
            s.iet_median.push(median(&mut iets[i]));
            s.settling_time.push(match self.acc.last_violation[i] {
                None => 0.0,
                Some(k) if k >= steps => f64::NAN,
                Some(k) => (k + 1) as f64 * dt,
            });
            s.final_error.push(self.acc.final_error[i]);
            s.rms_error.push((self.acc.sum_e2[i] / ticks).sqrt());
            s.rms_error_tail.push(if self.acc.tail_count > 0 {
                (self.acc.sum_e2_tail[i] / self.acc.tail_count as f64).sqrt()
            } else {
                f64::NAN
            });
            s.control_effort.push(self.acc.effort[i]);
        }
        s
    }

    fn finish(mut self, steps: usize) -> SimOutput {
        let summary = self.summary(steps);
        SimOutput {
            m: self.m,
            n: self.n,
            dt: self.sc.dt,
            steps,
            trajectory: self.traj.take(),
            events: self.events.take(),
            summary,
        }
    }

    fn fail(self, error: SimError, steps_done: usize) -> SimFailure {
        SimFailure {
            error,
            partial: Box::new(self.finish(steps_done)),
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    Tick,
    K2,
    K3,
    K4,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
