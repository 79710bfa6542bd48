//! The centralized laws (`paper`, `cancel`; N <= DENSE_LIMIT) on the grid: every
//! follower's `sigma` from the whole graph (`sigma = H e`), the triggers, then one dense
//! solve with the LU of `H` per component for the followers that fired (the formulas are
//! `central_law`'s). A child of the harness (its `Runner` methods); the `local` law is
//! `local_update` there and `local_pass::local_pass`.
//!
//! When all the followers share one trigger, the pass over them (`sigma` and the
//! trigger, follower by follower) is compiled once per rule and runs the copy of that
//! rule ([`TriggerParams::fixed`], as the local pass does): the trigger's matches on the
//! rule fold away, and its parameters and time-only threshold are read once per tick.

use super::Runner;
use super::chunks::{self, CHUNK, Cut, cut};
use super::kernels::{self, DYNAMIC_M, dim, error_sample};
use crate::fixed_rule::WithParams;
use crate::real::copy_short as copy;
use crate::rule::{SignalKind, TriggerParams};
use crate::sim::central_law::{HRows, Solve, central_controls};
use crate::sim::local_pass::{ChunkTriggers, PerKind, Shared};
use crate::sim::scenario::Scenario;
use crate::sim::stats::FollowerStats;
use crate::trigger::{Decision, TriggerState};

/// What the centralized laws' follower pass writes for a range of followers: tracking
/// errors, their rates (`m` values each) and the running statistics.
struct Errors<'a> {
    m: usize,
    e: &'a mut [f64],
    edot: &'a mut [f64],
    stats: &'a mut [FollowerStats],
}

impl Cut for Errors<'_> {
    fn len(&self) -> usize {
        self.stats.len()
    }

    fn split_off(&mut self, n: usize) -> Self {
        let n = n.min(self.len());
        Errors {
            m: self.m,
            e: cut(&mut self.e, n * self.m),
            edot: cut(&mut self.edot, n * self.m),
            stats: cut(&mut self.stats, n),
        }
    }
}

impl Runner<'_> {
    /// The tick of a centralized law: errors and their rates, statistics, triggers, the
    /// solve, events.
    pub(super) fn central_tick(&mut self, k: usize, t: f64, init: bool) {
        self.followers(k, init);
        if self.m == 1 {
            self.central_update::<1>(t, init);
        } else {
            self.central_update::<DYNAMIC_M>(t, init);
        }
        let (m, ev) = (self.m, self.events.as_mut());
        kernels::log_events(m, 0, (t, k), &self.decisions, &mut self.stats, &self.u, ev);
    }

    /// Errors, their rates and the statistics of every follower: chunk by chunk on
    /// rayon's threads in a parallel run, else in one pass.
    fn followers(&mut self, k: usize, init: bool) {
        let sc = self.sc;
        let (x, xdot, held) = (&self.x, &self.xdot, &self.u);
        let all = Errors {
            m: self.m,
            e: &mut self.e,
            edot: &mut self.edot,
            stats: &mut self.stats,
        };
        let one = self.m == 1;
        let pass = |i0: usize, c: Errors<'_>| {
            if one {
                follower_pass::<1>(sc, k, init, i0, x, xdot, held, c);
            } else {
                follower_pass::<DYNAMIC_M>(sc, k, init, i0, x, xdot, held, c);
            }
        };
        if self.parallel {
            chunks::for_each(true, all, CHUNK, |ci, c| pass(ci * CHUNK, c));
        } else {
            pass(0, all);
        }
    }

    /// The centralized laws (N <= DENSE_LIMIT): sigma = H e and the triggers, then one
    /// solve with H for the followers that fired.
    fn central_update<const M: usize>(&mut self, t: f64, init: bool) {
        let sc = self.sc;
        let pass = Decide::<M> {
            sc,
            t,
            init,
            e: &self.e,
            edot: &self.edot,
            sigma: &mut self.sigma,
            sigma_dot: &mut self.sigma_dot,
            s_ref: &mut self.s_ref,
            triggers: &mut self.triggers,
            decisions: &mut self.decisions,
        };
        let any = match sc.trigger_kinds() {
            [params] => params.fixed(OneTrigger {
                pass,
                threshold: self.thresholds[0],
            }),
            kinds => pass.run(&PerKind {
                kinds,
                thresholds: &self.thresholds,
            }),
        };
        if !any {
            return;
        }
        let lu = self.lu.as_ref().expect("centralized laws keep an LU of H");
        let decisions = &self.decisions;
        let fired = |i: usize| decisions[i].fired;
        let solve = Solve {
            lu,
            rhs: &mut self.rhs,
        };
        central_controls(sc, self.m, solve, &self.sigma, &self.f, fired, &mut self.u);
    }
}

/// The pass over the followers that decides who fires: each follower's `sigma = H e`
/// and its rate, then its trigger on the signal it watches.
struct Decide<'a, const M: usize> {
    sc: &'a Scenario,
    t: f64,
    init: bool,
    e: &'a [f64],
    edot: &'a [f64],
    sigma: &'a mut [f64],
    sigma_dot: &'a mut [f64],
    s_ref: &'a mut [f64],
    triggers: &'a mut [TriggerState<f64>],
    decisions: &'a mut [Decision<f64>],
}

impl<const M: usize> Decide<'_, M> {
    /// The pass with the followers' trigger parameters from `triggers_of`; whether any
    /// follower fired.
    #[inline(always)]
    fn run<P: ChunkTriggers>(self, triggers_of: &P) -> bool {
        let Decide {
            sc,
            t,
            init,
            e,
            edot,
            sigma,
            sigma_dot,
            s_ref,
            triggers,
            decisions,
        } = self;
        let m = dim::<M>(sc.m);
        let n = triggers.len();
        let rows = HRows::of(sc);
        let kinds = &sc.trigger_of()[..n];
        let (e, edot) = (&e[..n * m], &edot[..n * m]);
        let (sigma, sigma_dot, s_ref) = (
            &mut sigma[..n * m],
            &mut sigma_dot[..n * m],
            &mut s_ref[..n * m],
        );
        let decisions = &mut decisions[..n];
        let mut any = false;
        for (i, state) in triggers.iter_mut().enumerate() {
            let r = i * m..(i + 1) * m;
            let (sg, sgd) = (&mut sigma[r.clone()], &mut sigma_dot[r.clone()]);
            rows.sliding_at::<M>(i, e, edot, sg, sgd);
            let (params, tt) = triggers_of.of(kinds[i] as usize);
            let (s, sd): (&[f64], &[f64]) = match params.signal() {
                SignalKind::Tracking => (&e[r.clone()], &edot[r.clone()]),
                SignalKind::Sigma => (sg, sgd),
            };
            let d = if init {
                state.init(params, t, s)
            } else {
                state.step_with(params, tt, t, s, sd, &s_ref[r.clone()])
            };
            if d.fired {
                copy(&mut s_ref[r], s);
                any = true;
            }
            decisions[i] = d;
        }
        any
    }
}

/// [`Decide`] waiting for the followers' one trigger with its rule fixed.
struct OneTrigger<'a, const M: usize> {
    pass: Decide<'a, M>,
    threshold: f64,
}

impl<const M: usize> WithParams<f64> for OneTrigger<'_, M> {
    type Out = bool;

    #[inline(always)]
    fn with(self, params: TriggerParams<f64>) -> bool {
        let shared = Shared {
            params,
            threshold: self.threshold,
        };
        self.pass.run(&shared)
    }
}

/// Tracking errors, their rates and the running statistics of followers `i0..` at grid
/// index `k` (`held` is the control held over the step that just ended, for the effort).
/// Each buffer is cut to the range's rows once, so that the loop indexes within them.
#[allow(clippy::too_many_arguments)]
fn follower_pass<const M: usize>(
    sc: &Scenario,
    k: usize,
    init: bool,
    i0: usize,
    x: &[f64],
    xdot: &[f64],
    held: &[f64],
    out: Errors<'_>,
) {
    let m = dim::<M>(sc.m);
    let Errors { e, edot, stats, .. } = out;
    let n = stats.len();
    let own = (i0 + 1) * m..(i0 + 1 + n) * m;
    let (x0, v0) = (&x[..m], &xdot[..m]);
    let (xs, xdots) = (&x[own.clone()], &xdot[own]);
    let mine = i0 * m..(i0 + n) * m;
    let (alphas, held) = (&sc.offsets[mine.clone()], &held[mine]);
    let (e, edot) = (&mut e[..n * m], &mut edot[..n * m]);
    for (li, st) in stats.iter_mut().enumerate() {
        let r = li * m..(li + 1) * m;
        for ((d, &v), &v0) in edot[r.clone()].iter_mut().zip(&xdots[r.clone()]).zip(v0) {
            *d = v - v0;
        }
        let xi = (&xs[r.clone()], x0, &alphas[r.clone()]);
        error_sample(sc, k, init, xi, &held[r.clone()], &mut e[r], st);
    }
}
