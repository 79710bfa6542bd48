//! The centralized laws (`paper`, `cancel`; N <= DENSE_LIMIT) on the grid: every
//! follower's `sigma` from the whole graph (`sigma = H e`), the triggers, then one dense
//! solve with the LU of `H` per component for the followers that fired (the formulas are
//! `central_law`'s). A child of the harness (its `Runner` methods); the `local` law is
//! `local_update` there and `local_pass::local_pass`.

use super::Runner;
use super::chunks::{self, CHUNK, Cut, cut};
use super::kernels::{self, DYNAMIC_M, dim, follower_sample};
use crate::rule::SignalKind;
use crate::sim::central_law::{Solve, central_controls, sliding};
use crate::sim::scenario::Scenario;
use crate::sim::stats::FollowerStats;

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

    /// The centralized laws (N <= DENSE_LIMIT): sigma = H e, triggers, one solve with H.
    fn central_update<const M: usize>(&mut self, t: f64, init: bool) {
        let m = dim::<M>(self.m);
        sliding(
            self.sc,
            m,
            &self.e,
            &self.edot,
            &mut self.sigma,
            &mut self.sigma_dot,
        );
        let mut any = false;
        for i in 0..self.n {
            let r = i * m..(i + 1) * m;
            let params = self.sc.trigger(i);
            let (s, sd) = match params.signal() {
                SignalKind::Tracking => (&self.e[r.clone()], &self.edot[r.clone()]),
                SignalKind::Sigma => (&self.sigma[r.clone()], &self.sigma_dot[r.clone()]),
            };
            let d = if init {
                self.triggers[i].init(params, t, s)
            } else {
                let tt = self.thresholds[self.sc.trigger_kind(i)];
                self.triggers[i].step_with(params, tt, t, s, sd, &self.s_ref[r.clone()])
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
        let decisions = &self.decisions;
        let fired = |i: usize| decisions[i].fired;
        let solve = Solve {
            lu,
            rhs: &mut self.rhs,
        };
        central_controls(self.sc, m, solve, &self.sigma, &self.f, fired, &mut self.u);
    }
}

/// Tracking errors, their rates and the running statistics of followers `i0..` at grid
/// index `k` (`held` is the control held over the step that just ended, for the effort).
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
    for (li, i) in (i0..i0 + stats.len()).enumerate() {
        let r = li * m..(li + 1) * m;
        let held = &held[i * m..(i + 1) * m];
        follower_sample(
            sc,
            m,
            k,
            init,
            i,
            x,
            xdot,
            held,
            &mut e[r.clone()],
            Some(&mut edot[r]),
            &mut stats[li],
        );
    }
}
