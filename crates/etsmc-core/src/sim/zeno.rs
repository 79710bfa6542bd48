//! Zeno detection of located runs (README, "Zeno"): a follower that would fire
//! continuously, or whose events come ever faster.
//!
//! Two ways, both per follower: (a) its trigger function is still `>= 0` right after its
//! own update, with no dwell time to wait out (a level rule above its threshold): Zeno at
//! that instant; (b) its last `zeno_count` inter-event times are all below `zeno_tol`:
//! Zeno, with the accumulation time estimated from the last two of them as a geometric
//! series.

use std::vec;
use std::vec::Vec;

/// Where and when a follower was found Zeno.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZenoHit {
    /// The follower (1..N).
    pub agent: usize,
    /// When it was found Zeno.
    pub t: f64,
    /// The estimated accumulation time of its events.
    pub t_zeno: f64,
}

/// The accumulation time after an event at `t` whose inter-event time is `h`, the one
/// before being `h_prev`: the geometric series `t + h r / (1 - r)` with `r = h / h_prev`
/// when `r < 1`, else `t`.
pub fn zeno_time(t: f64, h: f64, h_prev: f64) -> f64 {
    let r = h / h_prev;
    if r.is_finite() && r < 1.0 {
        t + h * r / (1.0 - r)
    } else {
        t
    }
}

/// Per follower: how many inter-event times in a row were short, and the last two.
#[derive(Debug, Clone)]
pub(crate) struct ZenoWatch {
    count: usize,
    tol: f64,
    short: Vec<usize>,
    last: Vec<[f64; 2]>,
}

impl ZenoWatch {
    pub(crate) fn new(n: usize, count: usize, tol: f64) -> Self {
        ZenoWatch {
            count,
            tol,
            short: vec![0; n],
            last: vec![[f64::NAN; 2]; n],
        }
    }

    /// Follower `i` (0-based) fired at `t`, `iet` after its previous event (NaN for the
    /// first): way (b), the hit if it is Zeno now.
    pub(crate) fn event(&mut self, i: usize, t: f64, iet: f64) -> Option<ZenoHit> {
        if iet.is_nan() {
            return None;
        }
        let [_, h_prev] = self.last[i];
        self.last[i] = [h_prev, iet];
        if iet < self.tol {
            self.short[i] += 1;
        } else {
            self.short[i] = 0;
        }
        (self.short[i] >= self.count).then(|| ZenoHit {
            agent: i + 1,
            t,
            t_zeno: zeno_time(t, iet, h_prev),
        })
    }

    /// Way (a): follower `i` would fire continuously from `t` on.
    pub(crate) fn continuous(i: usize, t: f64) -> ZenoHit {
        ZenoHit {
            agent: i + 1,
            t,
            t_zeno: t,
        }
    }

    /// Follower `i` was regularized: its count starts again.
    pub(crate) fn reset(&mut self, i: usize) {
        self.short[i] = 0;
        self.last[i] = [f64::NAN; 2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometric_accumulation_time() {
        // Events at t_k = 1 - 2^-k: iet halves, so they accumulate at 1.
        let mut w = ZenoWatch::new(1, 5, 1e-1);
        let mut t_prev = 0.0;
        let mut hit = None;
        for k in 1..=12 {
            let t = 1.0 - 0.5f64.powi(k);
            hit = hit.or(w.event(0, t, t - t_prev));
            t_prev = t;
        }
        let hit = hit.expect("Zeno");
        // iet < 0.1 from k = 4 (0.0625) on, so the fifth short one is at k = 8.
        assert_eq!(hit.t, 1.0 - 0.5f64.powi(8));
        assert!((hit.t_zeno - 1.0).abs() < 1e-12, "{}", hit.t_zeno);
        assert_eq!(hit.agent, 1);
    }

    #[test]
    fn a_long_interval_restarts_the_count_and_constant_intervals_give_t() {
        let mut w = ZenoWatch::new(2, 3, 1e-3);
        assert!(w.event(1, 1.0, f64::NAN).is_none());
        assert!(w.event(1, 1.0005, 5e-4).is_none());
        assert!(w.event(1, 1.001, 5e-4).is_none());
        assert!(w.event(1, 2.0, 1.0).is_none());
        assert!(w.event(1, 2.0005, 5e-4).is_none());
        assert!(w.event(1, 2.001, 5e-4).is_none());
        let hit = w.event(1, 2.0015, 5e-4).expect("three short in a row");
        // r = 1: no accumulation point ahead, t_zeno = t.
        assert_eq!((hit.agent, hit.t, hit.t_zeno), (2, 2.0015, 2.0015));
        w.reset(1);
        assert!(w.event(1, 2.002, 5e-4).is_none());
    }
}
