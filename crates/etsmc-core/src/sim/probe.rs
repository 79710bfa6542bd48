//! The closed loop of a located run at one instant, without changing it: the agents'
//! rates under the held controls, every follower's trigger signal, and its trigger
//! function `g` (README, "Sampled or located events"). The same code gives the
//! right-hand side the integrator steps (with the dynamic triggers' `eta` as extra
//! states) and the values the watch brackets and refines; it computes the signals with
//! the laws' own code (`central_law::sliding`, `local_signal`) and `g` with the rules'
//! (`TriggerParams::measure`).
//!
//! The integrated vector `y` is the agents' states, leader first ((N + 1) m values), then
//! one `eta` per follower (0 and constant for the rules other than `dynamic`).

use std::vec;
use std::vec::Vec;

use super::central_law::sliding;
use super::kernels::{DYNAMIC_M, Published};
use super::scenario::{Law, Scenario};
use crate::local::{LeaderView, LocalInput, LocalScratch, local_signal};
use crate::rule::{Rule, SignalKind};

/// What the loop holds between events: the controls, the gaps' references, the
/// broadcasts (`local`) and the last event of every follower.
pub(crate) struct Held<'a> {
    pub u: &'a [f64],
    pub s_ref: &'a [f64],
    /// Follower `j`'s broadcast state and rate at `2 m j..2 m (j + 1)` (see
    /// [`Published`]); unused by the centralized laws.
    pub published: &'a [f64],
    pub t_last: &'a [f64],
}

/// Buffers of one evaluation; after [`Probe::eval`] they hold the values at its instant.
pub(crate) struct Probe {
    m: usize,
    n: usize,
    cache: Vec<f64>,
    /// Drifts (leader: `v0`), disturbances and true rates of all agents.
    pub f: Vec<f64>,
    d: Vec<f64>,
    pub xdot: Vec<f64>,
    /// Per follower: tracking error and rate, the law's sliding variable and rate, the
    /// trigger signal and rate.
    pub e: Vec<f64>,
    edot: Vec<f64>,
    pub sigma: Vec<f64>,
    sigma_dot: Vec<f64>,
    pub s: Vec<f64>,
    pub s_dot: Vec<f64>,
    /// Per follower: `g`, the signal the rule saw, the threshold, and the dynamic rule's
    /// input `w` (0 for the others).
    pub g: Vec<f64>,
    pub signal: Vec<f64>,
    pub threshold: Vec<f64>,
    w: Vec<f64>,
    /// Scratch of `local_signal`.
    ref_v: Vec<f64>,
    ref_x: Vec<f64>,
    /// Some follower's rule reads `s'` (`sinha2017`).
    rates_in_g: bool,
    /// `0..=N`, for [`Model::drift_each`](super::model::Model::drift_each).
    agents: Vec<u32>,
    /// Any follower with a dynamic rule (only then does the right-hand side need the
    /// signals).
    dynamic: bool,
}

impl Probe {
    pub(crate) fn new(sc: &Scenario) -> Self {
        let (m, n) = (sc.m, sc.followers());
        let na = (n + 1) * m;
        let nf = n * m;
        Probe {
            m,
            n,
            cache: vec![0.0; sc.model.cache_len()],
            f: vec![0.0; na],
            d: vec![0.0; na],
            xdot: vec![0.0; na],
            e: vec![0.0; nf],
            edot: vec![0.0; nf],
            sigma: vec![0.0; nf],
            sigma_dot: vec![0.0; nf],
            s: vec![0.0; nf],
            s_dot: vec![0.0; nf],
            g: vec![0.0; n],
            signal: vec![0.0; n],
            threshold: vec![0.0; n],
            w: vec![0.0; n],
            ref_v: vec![0.0; m],
            ref_x: vec![0.0; m],
            agents: (0..=n as u32).collect(),
            rates_in_g: (0..n).any(|i| matches!(sc.trigger(i).rule(), Rule::Sinha2017 { .. })),
            dynamic: (0..n).any(|i| matches!(sc.trigger(i).rule(), Rule::Dynamic { .. })),
        }
    }

    /// Everything at `(t, y)`: rates, signals and (`triggers`) every follower's `g`.
    pub(crate) fn eval(
        &mut self,
        sc: &Scenario,
        held: &Held<'_>,
        t: f64,
        y: &[f64],
        triggers: bool,
    ) {
        self.rates(sc, held.u, t, y);
        self.signals(sc, held, t, y);
        self.measure(sc, held, t, y, triggers);
    }

    /// Every follower's `g` at `(t, y)` (the watch and the refinement, the gaps, the
    /// recorded rows): as [`Probe::eval`], but without the rates when no rule reads `s'`
    /// (only `sinha2017` does; the others' `g` is a function of the states and `t`),
    /// which leaves the rates and the signals' rates stale.
    pub(crate) fn eval_g(&mut self, sc: &Scenario, held: &Held<'_>, t: f64, y: &[f64]) {
        if self.rates_in_g {
            self.rates(sc, held.u, t, y);
        }
        self.signals(sc, held, t, y);
        self.measure(sc, held, t, y, true);
    }

    /// The right-hand side `dy = F(t, y)` the integrator steps.
    pub(crate) fn rhs(
        &mut self,
        sc: &Scenario,
        held: &Held<'_>,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) {
        self.rates(sc, held.u, t, y);
        let na = self.xdot.len();
        dy[..na].copy_from_slice(&self.xdot);
        if !self.dynamic {
            dy[na..].fill(0.0);
            return;
        }
        self.signals(sc, held, t, y);
        self.measure(sc, held, t, y, false);
        for i in 0..self.n {
            dy[na + i] = match sc.trigger(i).rule() {
                // eta' = -lambda eta + (delta |s| - |eps|)
                Rule::Dynamic { lambda, .. } => -*lambda * y[na + i] + self.w[i],
                _ => 0.0,
            };
        }
    }

    /// Drifts, disturbances and true rates of all agents at `(t, x)`.
    fn rates(&mut self, sc: &Scenario, u: &[f64], t: f64, y: &[f64]) {
        let m = self.m;
        let na = (self.n + 1) * m;
        let model = &*sc.model;
        model.prepare(t, &mut self.cache);
        // All agents in one call: the same numbers as agent by agent, less setup.
        model.drift_each(&self.agents, t, &y[..na], &self.cache, &mut self.f);
        for a in 0..=self.n {
            let r = a * m..(a + 1) * m;
            if model.is_disturbed(a) {
                model.disturbance(a, t, &self.cache, &mut self.d[r.clone()]);
            }
            for c in r {
                let held = if a > 0 { u[c - m] } else { 0.0 };
                self.xdot[c] = self.f[c] + self.d[c] + held;
            }
        }
    }

    /// Tracking errors, the law's sliding variables and the trigger signals (with their
    /// rates), as the sampled harness computes them.
    fn signals(&mut self, sc: &Scenario, held: &Held<'_>, t: f64, y: &[f64]) {
        let m = self.m;
        for i in 0..self.n {
            for c in 0..m {
                let q = i * m + c;
                self.e[q] = y[(i + 1) * m + c] - y[c] - sc.offsets[q];
                self.edot[q] = self.xdot[(i + 1) * m + c] - self.xdot[c];
            }
        }
        if sc.law != Law::Local {
            sliding(
                sc,
                m,
                &self.e,
                &self.edot,
                &mut self.sigma,
                &mut self.sigma_dot,
            );
            for i in 0..self.n {
                let r = i * m..(i + 1) * m;
                let (s, sd) = match sc.trigger(i).signal() {
                    SignalKind::Tracking => (&self.e[r.clone()], &self.edot[r.clone()]),
                    SignalKind::Sigma => (&self.sigma[r.clone()], &self.sigma_dot[r.clone()]),
                };
                self.s[r.clone()].copy_from_slice(s);
                self.s_dot[r].copy_from_slice(sd);
            }
            return;
        }
        for i in 0..self.n {
            let r = i * m..(i + 1) * m;
            let a = (i + 1) * m..(i + 2) * m;
            let law = sc.local_law(i);
            let leader = (law.pin() > 0.0).then_some(LeaderView {
                x0: &y[..m],
                v0: &self.f[..m],
            });
            let mut scratch = LocalScratch {
                sigma: &mut self.sigma[r.clone()],
                sigma_dot: &mut self.sigma_dot[r.clone()],
                s: &mut self.s[r.clone()],
                s_dot: &mut self.s_dot[r.clone()],
                ref_v: &mut self.ref_v,
                ref_x: &mut self.ref_x,
            };
            let nbrs = Published::<DYNAMIC_M>::of(sc, i, held.published);
            let input = LocalInput {
                t,
                x: &y[a.clone()],
                xdot: &self.xdot[a],
                alpha: &sc.offsets[r],
                leader,
                init: false,
                time_threshold: None,
            };
            local_signal(&law, &mut scratch, &nbrs, &input);
        }
    }

    /// Every follower's `g` (when `triggers`) and the dynamic rules' inputs `w`.
    fn measure(&mut self, sc: &Scenario, held: &Held<'_>, t: f64, y: &[f64], triggers: bool) {
        let (m, na) = (self.m, (self.n + 1) * self.m);
        for i in 0..self.n {
            let p = sc.trigger(i);
            let dynamic = matches!(p.rule(), Rule::Dynamic { .. });
            if !triggers && !dynamic {
                continue;
            }
            let r = i * m..(i + 1) * m;
            let (value, threshold, signal, w) = p.measure(
                p.time_threshold(t),
                t - held.t_last[i],
                y[na + i],
                &self.s[r.clone()],
                &self.s_dot[r.clone()],
                &held.s_ref[r],
            );
            self.g[i] = value - threshold;
            self.signal[i] = signal;
            self.threshold[i] = threshold;
            self.w[i] = w;
        }
    }
}
