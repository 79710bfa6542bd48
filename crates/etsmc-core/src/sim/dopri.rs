//! The integrators of located runs (README, "Sampled or located events"): the
//! Dormand–Prince 5(4) pair with its continuous extension of order 4 (`method = "dopri5"`,
//! adaptive), and classical RK4 with the cubic Hermite interpolant of the step
//! (`method = "rk4"`). Both give a dense output over every accepted step, on which the
//! located harness watches the triggers and records the grid.
//!
//! The coefficients are those of Dormand & Prince (1980) and the dense output is
//! Shampine's (1986), written in the nested form `y0 + θ (r2 + (1-θ) (r3 + θ (r4 +
//! (1-θ) r5)))`; with `r5 = 0` the same form is the cubic Hermite interpolant of `y0`,
//! `y1`, `f0`, `f1`, which is how RK4 steps share [`Dense`].

use std::vec;
use std::vec::Vec;

/// The integrator of a located run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Classical RK4 with step `dt` (cut at events), cubic Hermite dense output.
    Rk4,
    /// Dormand–Prince 5(4), adaptive (`rtol`, `atol`), steps up to `dt`.
    Dopri5,
}

impl Method {
    /// The name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Dopri5 => "dopri5",
        }
    }
}

// Nodes, stage weights, 5th-order weights (b7 = 0: the last stage is f(t1, y1), FSAL).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// The error estimate: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Shampine's dense output.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// A right-hand side `out = F(t, y)`.
pub(crate) trait Rhs {
    /// Writes `F(t, y)` into `out`.
    fn eval(&mut self, t: f64, y: &[f64], out: &mut [f64]);
}

impl<F: FnMut(f64, &[f64], &mut [f64])> Rhs for F {
    fn eval(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        self(t, y, out)
    }
}

/// The dense output of one step from `t0` to `t0 + h`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Dense {
    t0: f64,
    h: f64,
    /// `y0`, then the four nested coefficients.
    r: [Vec<f64>; 5],
}

impl Dense {
    pub(crate) fn new(n: usize) -> Self {
        Dense {
            t0: 0.0,
            h: 0.0,
            r: core::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// The solution at `t` in `[t0, t0 + h]`: `y0` exactly at `t0`.
    pub(crate) fn eval(&self, t: f64, out: &mut [f64]) {
        let th = if self.h > 0.0 {
            (t - self.t0) / self.h
        } else {
            0.0
        };
        let th1 = 1.0 - th;
        let [r1, r2, r3, r4, r5] = &self.r;
        for q in 0..out.len() {
            out[q] = r1[q] + th * (r2[q] + th1 * (r3[q] + th * (r4[q] + th1 * r5[q])));
        }
    }
}

/// One integrator with its stage buffers, for systems of `n` values.
pub(crate) struct Stepper {
    method: Method,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    /// The solution at the end of the last attempt and the right-hand side there.
    pub y1: Vec<f64>,
    pub f1: Vec<f64>,
}

impl Stepper {
    pub(crate) fn new(method: Method, n: usize) -> Self {
        Stepper {
            method,
            k: core::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            y1: vec![0.0; n],
            f1: vec![0.0; n],
        }
    }

    /// One step from `(t0, y0)` (`f0 = F(t0, y0)`) to `t1`: [`Stepper::y1`] and
    /// [`Stepper::f1`] hold the result. Returns the scaled error norm of the step
    /// (accept when `<= 1`; NaN when the solution is not finite; 0 for RK4).
    pub(crate) fn attempt(
        &mut self,
        rhs: &mut impl Rhs,
        (t0, t1): (f64, f64),
        y0: &[f64],
        f0: &[f64],
        (rtol, atol): (f64, f64),
    ) -> f64 {
        let h = t1 - t0;
        let n = y0.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let tmp = &mut self.tmp;
        k1.copy_from_slice(f0);
        match self.method {
            Method::Rk4 => {
                let h2 = 0.5 * h;
                for q in 0..n {
                    tmp[q] = y0[q] + h2 * k1[q];
                }
                rhs.eval(t0 + h2, tmp, k2);
                for q in 0..n {
                    tmp[q] = y0[q] + h2 * k2[q];
                }
                rhs.eval(t0 + h2, tmp, k3);
                for q in 0..n {
                    tmp[q] = y0[q] + h * k3[q];
                }
                rhs.eval(t1, tmp, k4);
                let w = h / 6.0;
                for q in 0..n {
                    self.y1[q] = y0[q] + w * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]);
                }
                rhs.eval(t1, &self.y1, &mut self.f1);
                if self.y1.iter().all(|v| v.is_finite()) {
                    0.0
                } else {
                    f64::NAN
                }
            }
            Method::Dopri5 => {
                for q in 0..n {
                    tmp[q] = y0[q] + h * A21 * k1[q];
                }
                rhs.eval(t0 + C2 * h, tmp, k2);
                for q in 0..n {
                    tmp[q] = y0[q] + h * (A31 * k1[q] + A32 * k2[q]);
                }
                rhs.eval(t0 + C3 * h, tmp, k3);
                for q in 0..n {
                    tmp[q] = y0[q] + h * (A41 * k1[q] + A42 * k2[q] + A43 * k3[q]);
                }
                rhs.eval(t0 + C4 * h, tmp, k4);
                for q in 0..n {
                    tmp[q] = y0[q] + h * (A51 * k1[q] + A52 * k2[q] + A53 * k3[q] + A54 * k4[q]);
                }
                rhs.eval(t0 + C5 * h, tmp, k5);
                for q in 0..n {
                    tmp[q] = y0[q]
                        + h * (A61 * k1[q] + A62 * k2[q] + A63 * k3[q] + A64 * k4[q] + A65 * k5[q]);
                }
                rhs.eval(t1, tmp, k6);
                for q in 0..n {
                    self.y1[q] = y0[q]
                        + h * (B1 * k1[q] + B3 * k3[q] + B4 * k4[q] + B5 * k5[q] + B6 * k6[q]);
                }
                rhs.eval(t1, &self.y1, k7);
                self.f1.copy_from_slice(k7);
                let mut acc = 0.0;
                for q in 0..n {
                    let err = h
                        * (E1 * k1[q]
                            + E3 * k3[q]
                            + E4 * k4[q]
                            + E5 * k5[q]
                            + E6 * k6[q]
                            + E7 * k7[q]);
                    let sc = atol + rtol * y0[q].abs().max(self.y1[q].abs());
                    acc += (err / sc) * (err / sc);
                }
                let norm = (acc / n.max(1) as f64).sqrt();
                if norm.is_finite() && self.y1.iter().all(|v| v.is_finite()) {
                    norm
                } else {
                    f64::NAN
                }
            }
        }
    }

    /// The dense output of the step just attempted (and accepted) from `(t0, y0, f0)`
    /// to `t1`.
    pub(crate) fn dense(&self, (t0, t1): (f64, f64), y0: &[f64], f0: &[f64], d: &mut Dense) {
        let h = t1 - t0;
        d.t0 = t0;
        d.h = h;
        let [r1, r2, r3, r4, r5] = &mut d.r;
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        for q in 0..y0.len() {
            let dy = self.y1[q] - y0[q];
            let bspl = h * f0[q] - dy;
            r1[q] = y0[q];
            r2[q] = dy;
            r3[q] = bspl;
            r4[q] = dy - h * self.f1[q] - bspl;
            r5[q] = match self.method {
                Method::Rk4 => 0.0,
                Method::Dopri5 => {
                    h * (D1 * k1[q]
                        + D3 * k3[q]
                        + D4 * k4[q]
                        + D5 * k5[q]
                        + D6 * k6[q]
                        + D7 * k7[q])
                }
            };
        }
    }
}

/// The factor the next step size gets after a step with scaled error `err`
/// (`0.9 err^(-1/5)`, kept in `[0.2, 10]`, and at most 1 right after a rejection).
pub(crate) fn step_factor(err: f64, after_reject: bool) -> f64 {
    let fac = if err > 0.0 {
        0.9 * err.powf(-0.2)
    } else {
        10.0
    };
    let hi = if after_reject { 1.0 } else { 10.0 };
    fac.clamp(0.2, hi)
}

/// A first step size for `y' = F(t, y)` from `(t0, y0)` (Hairer, Nørsett & Wanner,
/// Solving ODE I, II.4): from the sizes of `y0`, `f0` and a trial Euler step, at most
/// `h_max`.
pub(crate) fn initial_step(
    rhs: &mut impl Rhs,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    (rtol, atol): (f64, f64),
    h_max: f64,
) -> f64 {
    let n = y0.len().max(1) as f64;
    let scale = |q: usize| atol + rtol * y0[q].abs();
    let rms =
        |v: &dyn Fn(usize) -> f64| ((0..y0.len()).map(|q| v(q) * v(q)).sum::<f64>() / n).sqrt();
    let d0 = rms(&|q| y0[q] / scale(q));
    let d1 = rms(&|q| f0[q] / scale(q));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(h_max);
    let y1: Vec<f64> = (0..y0.len()).map(|q| y0[q] + h0 * f0[q]).collect();
    let mut f1 = vec![0.0; y0.len()];
    rhs.eval(t0 + h0, &y1, &mut f1);
    let d2 = rms(&|q| (f1[q] - f0[q]) / scale(q)) / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(0.2)
    };
    (100.0 * h0).min(h1).min(h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates `rhs` from `t = 0` to `t_end` in `steps` equal steps.
    fn fixed(method: Method, y0: &[f64], t_end: f64, steps: usize, mut rhs: impl Rhs) -> Vec<f64> {
        let n = y0.len();
        let mut st = Stepper::new(method, n);
        let (mut y, mut f) = (y0.to_vec(), vec![0.0; n]);
        rhs.eval(0.0, &y, &mut f);
        for k in 0..steps {
            let t = (
                k as f64 * t_end / steps as f64,
                (k + 1) as f64 * t_end / steps as f64,
            );
            st.attempt(&mut rhs, t, &y, &f, (1e-6, 1e-6));
            y.copy_from_slice(&st.y1);
            f.copy_from_slice(&st.f1);
        }
        y
    }

    fn decay(t_end: f64, method: Method, steps: usize) -> f64 {
        let a = 1.3;
        let y = fixed(
            method,
            &[2.0],
            t_end,
            steps,
            |_t: f64, y: &[f64], o: &mut [f64]| o[0] = -a * y[0],
        );
        (y[0] - 2.0 * (-a * t_end).exp()).abs()
    }

    #[test]
    fn order_of_convergence_on_exponential_decay() {
        // Halving the step divides the global error by 2^p.
        for (method, p) in [(Method::Rk4, 4.0), (Method::Dopri5, 5.0)] {
            let (e1, e2) = (decay(3.0, method, 20), decay(3.0, method, 40));
            let order = (e1 / e2).log2();
            assert!((order - p).abs() < 0.3, "{method:?}: order {order}");
        }
    }

    #[test]
    fn dopri5_matches_a_forced_oscillator_closed_form() {
        // y'' = -w^2 y: y = cos(w t), y' = -w sin(w t); adaptive steps at rtol 1e-10.
        let w = 2.0;
        let mut rhs = |_t: f64, y: &[f64], o: &mut [f64]| {
            o[0] = y[1];
            o[1] = -w * w * y[0];
        };
        let tol = (1e-10, 1e-12);
        let mut st = Stepper::new(Method::Dopri5, 2);
        let (mut t, mut y, mut f) = (0.0, vec![1.0, 0.0], vec![0.0; 2]);
        rhs.eval(t, &y, &mut f);
        let mut h = initial_step(&mut rhs, t, &y, &f, tol, 1.0);
        let mut dense = Dense::new(2);
        let mut worst_dense: f64 = 0.0;
        while t < 10.0 {
            let t1 = (t + h).min(10.0);
            let err = st.attempt(&mut rhs, (t, t1), &y, &f, tol);
            if err <= 1.0 {
                st.dense((t, t1), &y, &f, &mut dense);
                let mut out = [0.0; 2];
                for j in 1..4 {
                    let tm = t + (t1 - t) * j as f64 / 4.0;
                    dense.eval(tm, &mut out);
                    worst_dense = worst_dense.max((out[0] - (w * tm).cos()).abs());
                }
                t = t1;
                y.copy_from_slice(&st.y1);
                f.copy_from_slice(&st.f1);
            }
            let rejected = err > 1.0;
            h = (t1 - t).max(h) * step_factor(err, rejected);
            h = h.min(1.0);
        }
        assert!((y[0] - (w * 10.0).cos()).abs() < 1e-8, "{}", y[0]);
        assert!((y[1] + w * (w * 10.0).sin()).abs() < 2e-8, "{}", y[1]);
        assert!(worst_dense < 1e-8, "dense output error {worst_dense}");
    }

    /// The largest error of the dense output inside one step of size `h` of y' = y from
    /// y(0) = 1 (closed form e^t).
    fn dense_error(method: Method, h: f64) -> f64 {
        let mut rhs = |_t: f64, y: &[f64], o: &mut [f64]| o[0] = y[0];
        let mut st = Stepper::new(method, 1);
        st.attempt(&mut rhs, (0.0, h), &[1.0], &[1.0], (1e-6, 1e-6));
        let mut d = Dense::new(1);
        st.dense((0.0, h), &[1.0], &[1.0], &mut d);
        let mut out = [0.0];
        (1..10)
            .map(|j| {
                let t = h * j as f64 / 10.0;
                d.eval(t, &mut out);
                (out[0] - t.exp()).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn dense_output_orders_and_end_points() {
        // Local interpolation error: h^5 for Shampine's quartic (order 4), h^4 for the
        // cubic Hermite of an RK4 step (whose own error is h^5).
        for (method, p) in [(Method::Dopri5, 5.0), (Method::Rk4, 4.0)] {
            let (e1, e2) = (dense_error(method, 0.2), dense_error(method, 0.1));
            let order = (e1 / e2).log2();
            assert!((order - p).abs() < 0.35, "{method:?}: order {order}");
        }
        let mut rhs = |_t: f64, y: &[f64], o: &mut [f64]| o[0] = -y[0];
        let mut st = Stepper::new(Method::Dopri5, 1);
        st.attempt(&mut rhs, (0.5, 0.75), &[3.0], &[-3.0], (1e-6, 1e-6));
        let mut d = Dense::new(1);
        st.dense((0.5, 0.75), &[3.0], &[-3.0], &mut d);
        let mut out = [0.0];
        d.eval(0.5, &mut out);
        assert_eq!(out[0], 3.0);
        d.eval(0.75, &mut out);
        assert!((out[0] - st.y1[0]).abs() <= 1e-15 * st.y1[0].abs());
    }

    #[test]
    fn error_estimate_is_of_fifth_order() {
        // The estimate of one step of y' = y scales as h^5 (the 4th-order solution's
        // local error).
        let est = |h: f64| {
            let mut rhs = |_t: f64, y: &[f64], o: &mut [f64]| o[0] = y[0];
            let mut st = Stepper::new(Method::Dopri5, 1);
            // atol = 1, rtol = 0: the norm is the raw error.
            st.attempt(&mut rhs, (0.0, h), &[1.0], &[1.0], (0.0, 1.0))
        };
        let order = (est(0.2) / est(0.1)).log2();
        assert!((order - 5.0).abs() < 0.3, "order {order}");
        assert_eq!(step_factor(0.0, false), 10.0);
        assert_eq!(step_factor(1e9, false), 0.2);
        assert_eq!(step_factor(1e-9, true), 1.0);
    }
}
