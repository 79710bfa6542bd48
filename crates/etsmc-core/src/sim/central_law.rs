//! The two formulas of the centralized laws (`paper`, `cancel`; N <= DENSE_LIMIT; README,
//! Semantics): every follower's sliding variable from the whole graph, `sigma = H e` (and
//! its rate `H e'`), and the new controls of the followers that fired, from one dense
//! solve with the LU of `H` per component. The sampled harness's centralized tick
//! (`central.rs`), the located run's instants and its probe all call these.

use super::kernels::{DYNAMIC_M, dim};
use super::lu::StoppableLu;
use super::scenario::{Law, Scenario};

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
    let rows = HRows::of(sc);
    let out = sigma.chunks_exact_mut(m).zip(sigma_dot.chunks_exact_mut(m));
    for (i, (s, sd)) in out.enumerate() {
        rows.sliding_at::<M>(i, e, edot, s, sd);
    }
}

/// The rows of `H = L + B` as the sliding variables read them: each follower's in-degree
/// plus pinning on the diagonal, its in-neighbours and their weights off it.
pub(crate) struct HRows<'a> {
    m: usize,
    degrees: &'a [f64],
    pins: &'a [f64],
    /// Follower `i`'s in-neighbours are `cols[rows[i]..rows[i + 1]]`, weights alike.
    rows: &'a [usize],
    cols: &'a [usize],
    weights: &'a [f64],
}

impl<'a> HRows<'a> {
    /// The rows of `sc`'s graph, each buffer cut to its length once.
    #[inline(always)]
    pub(crate) fn of(sc: &'a Scenario) -> Self {
        let g = &sc.graph;
        let n = g.len();
        let cols = g.cols();
        HRows {
            m: sc.m,
            degrees: &g.in_degree()[..n],
            pins: &g.pinning()[..n],
            rows: &g.rows()[..=n],
            cols,
            weights: &g.weights()[..cols.len()],
        }
    }

    /// Follower `i`'s `sigma_i = (d_i + b_i) e_i - sum_j a_ij e_j` and its rate from
    /// `edot` alike (`M`: see [`dim`]), into `sigma` and `sigma_dot` (its `m` values).
    #[inline(always)]
    pub(crate) fn sliding_at<const M: usize>(
        &self,
        i: usize,
        e: &[f64],
        edot: &[f64],
        sigma: &mut [f64],
        sigma_dot: &mut [f64],
    ) {
        let m = dim::<M>(self.m);
        let w = self.degrees[i] + self.pins[i];
        let row = self.rows[i]..self.rows[i + 1];
        let (cols, weights) = (&self.cols[row.clone()], &self.weights[row]);
        for c in 0..m {
            let q = i * m + c;
            let mut s = w * e[q];
            let mut sd = w * edot[q];
            for (&j, &a) in cols.iter().zip(weights) {
                s -= a * e[j * m + c];
                sd -= a * edot[j * m + c];
            }
            sigma[c] = s;
            sigma_dot[c] = sd;
        }
    }
}

/// The LU of `H` and a right-hand side of N values to solve with.
pub(crate) struct Solve<'a> {
    pub lu: &'a StoppableLu,
    pub rhs: &'a mut [f64],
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
    if m == 1 {
        controls_m::<1>(sc, solve, sigma, f, fired, u);
    } else {
        controls_m::<DYNAMIC_M>(sc, solve, sigma, f, fired, u);
    }
}

/// [`central_controls`] for `M` components (`DYNAMIC_M`: the scenario's `m`).
#[inline(always)]
fn controls_m<const M: usize>(
    sc: &Scenario,
    solve: Solve<'_>,
    sigma: &[f64],
    f: &[f64],
    fired: impl Fn(usize) -> bool,
    u: &mut [f64],
) {
    let m = dim::<M>(sc.m);
    let Solve { lu, rhs } = solve;
    let n = rhs.len();
    let (sigma, u, f) = (&sigma[..n * m], &mut u[..n * m], &f[..(n + 1) * m]);
    let paper = sc.law == Law::Paper;
    for c in 0..m {
        let v0 = f[c];
        for (i, y) in rhs.iter_mut().enumerate() {
            let q = i * m + c;
            let r = sc.reaching.scalar(sigma[q]);
            *y = if paper { r + f[q + m] - v0 } else { r };
        }
        // H is nonsingular (checked when the scenario was built): solve in place.
        if !lu.solve_mut(rhs) {
            rhs.fill(f64::NAN);
        }
        for (i, &y) in rhs.iter().enumerate() {
            if fired(i) {
                let q = i * m + c;
                u[q] = if paper { -y } else { -f[q + m] + v0 - y };
            }
        }
    }
}
