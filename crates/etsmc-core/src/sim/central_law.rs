//! The two formulas of the centralized laws (`paper`, `cancel`; N <= DENSE_LIMIT; README,
//! Semantics): every follower's sliding variable from the whole graph, `sigma = H e` (and
//! its rate `H e'`), and the new controls of the followers that fired, from one dense
//! solve with the LU of `H` per component. The sampled harness's centralized tick
//! (`central.rs`), the located run's instants and its probe all call these.

use nalgebra::DVector;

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
