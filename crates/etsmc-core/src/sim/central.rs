//! The centralized laws (`paper`, `cancel`; N <= DENSE_LIMIT): every follower's `sigma`
//! from the whole graph (`sigma = H e`), the triggers, then one dense solve with the LU of
//! `H` per component for the followers that fired. A child of the harness (its `Runner`
//! methods); the `local` law is `local_update` there and `kernels::local_pass`.

use nalgebra::DVector;

use super::Runner;
use super::chunks::{self, CHUNK, Errors};
use super::kernels::{self, DYNAMIC_M, dim, follower_sample};
use crate::rule::SignalKind;
use crate::sim::lu::StoppableLu;
use crate::sim::scenario::{Law, Scenario};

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

/// `sigma = H e` and its rate `H e'` of every follower (`m` components each).
pub(crate) fn sliding(
    sc: &Scenario,
    m: usize,
    e: &[f64],
    edot: &[f64],
    sigma: &mut [f64],
    sigma_dot: &mut [f64],
) {
    if m == 1 {
        sliding_m::<1>(sc, e, edot, sigma, sigma_dot);
    } else {
        sliding_m::<DYNAMIC_M>(sc, e, edot, sigma, sigma_dot);
    }
}

/// [`sliding`] for `M` components (`DYNAMIC_M`: the scenario's `m`).
fn sliding_m<const M: usize>(
    sc: &Scenario,
    e: &[f64],
    edot: &[f64],
    sigma: &mut [f64],
    sigma_dot: &mut [f64],
) {
    let m = dim::<M>(sc.m);
    let g = &sc.graph;
    let w = g.in_degree().iter().zip(g.pinning()).map(|(d, p)| d + p);
    for (i, w) in w.enumerate() {
        for c in 0..m {
            let q = i * m + c;
            let mut s = w * e[q];
            let mut sd = w * edot[q];
            for (j, a) in g.neighbours(i) {
                s -= a * e[j * m + c];
                sd -= a * edot[j * m + c];
            }
            sigma[q] = s;
            sigma_dot[q] = sd;
        }
    }
}

/// The LU of `H` and a right-hand side of N values to solve with.
pub(crate) struct Solve<'a> {
    pub lu: &'a StoppableLu,
    pub rhs: &'a mut DVector<f64>,
}

/// The new controls of the followers `i` with `fired(i)`, from `sigma` and the drifts `f`
/// (leader first) now: `paper`: `u = -H^-1 (r(sigma) + F - 1 v0)`, `cancel`:
/// `u = -F + 1 v0 - H^-1 r(sigma)`; one solve per component.
pub(crate) fn central_controls(
    sc: &Scenario,
    m: usize,
    solve: Solve<'_>,
    sigma: &[f64],
    f: &[f64],
    fired: impl Fn(usize) -> bool,
    u: &mut [f64],
) {
    let Solve { lu, rhs } = solve;
    let n = sc.graph.len();
    for c in 0..m {
        let v0 = f[c];
        for i in 0..n {
            let q = i * m + c;
            let r = sc.reaching.scalar(sigma[q]);
            rhs[i] = match sc.law {
                Law::Paper => r + f[(i + 1) * m + c] - v0,
                _ => r,
            };
        }
        // H is nonsingular (checked when the scenario was built): solve in place.
        if !lu.solve_mut(rhs) {
            rhs.fill(f64::NAN);
        }
        for i in 0..n {
            if fired(i) {
                let q = i * m + c;
                u[q] = match sc.law {
                    Law::Paper => -rhs[i],
                    _ => -f[(i + 1) * m + c] + v0 - rhs[i],
                };
            }
        }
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
