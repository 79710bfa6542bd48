//! The watch of a located run (a child of `located.rs`): the clocks of the interval
//! rules, and every watched follower's `g` on the dense output of each accepted step,
//! bracketed on [`WATCH_POINTS`] points and refined by the Illinois method.

use std::vec::Vec;

use super::{Run, WATCH_POINTS};
use crate::real::elapsed_reached;
use crate::rule::Rule;
use crate::sim::probe::Held;

impl Run<'_> {
    /// The next instant at which a follower's clock runs out after `t` (a periodic
    /// sample, a heartbeat, the end of a dwell time), or the end of the run; `true` when
    /// it is a follower's.
    pub(super) fn next_clock(&self) -> (f64, bool) {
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
    pub(super) fn watched(&self, i: usize) -> bool {
        !matches!(self.sc.trigger(i).rule(), Rule::Periodic { .. })
            && elapsed_reached(self.t - self.t_last[i], self.min_eff[i])
    }

    /// Watches every watched follower's `g` on the step's dense output; the earliest
    /// located event in `(t0, t1]`, if any. Leaves `g_prev` at the step's end otherwise.
    pub(super) fn watch(&mut self, t0: f64, t1: f64) -> Option<f64> {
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
    pub(super) fn g_at(&mut self, t: f64) {
        self.dense.eval(t, &mut self.ytmp);
        let held = held!(self);
        self.probe.eval_g(self.sc, &held, t, &self.ytmp);
    }

    /// Follower `i`'s crossing in `(a, b]` with `g(a) = ga < 0 <= g(b) = gb`: the Illinois
    /// method until the bracket is at most `event_tol` wide; its right end (where
    /// `g >= 0`).
    pub(super) fn refine(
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
}
