//! Running per-follower statistics and the summary (README, Data).

use std::vec::Vec;

use super::record::{EventLog, Summary};

/// What the harness accumulates for one follower while it runs (O(1) memory).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FollowerStats {
    pub events: u64,
    pub last_t: f64,
    /// Grid index of the last event.
    pub last_step: u64,
    pub iet_min: f64,
    pub iet_max: f64,
    /// Last grid index at which `|e| > settle_tol`.
    pub last_violation: Option<usize>,
    pub sum_e2: f64,
    pub sum_e2_tail: f64,
    pub effort: f64,
    pub final_error: f64,
}

impl Default for FollowerStats {
    fn default() -> Self {
        Self {
            events: 0,
            last_t: 0.0,
            last_step: 0,
            iet_min: f64::INFINITY,
            iet_max: f64::NEG_INFINITY,
            last_violation: None,
            sum_e2: 0.0,
            sum_e2_tail: 0.0,
            effort: 0.0,
            final_error: f64::NAN,
        }
    }
}

impl FollowerStats {
    /// Adds the tracking error `err = |e_i(t_k)|` of grid index `k`.
    #[inline]
    pub fn observe(&mut self, k: usize, err: f64, tail: bool, tol: f64) {
        self.sum_e2 += err * err;
        if tail {
            self.sum_e2_tail += err * err;
        }
        if err > tol || err.is_nan() {
            self.last_violation = Some(k);
        }
        self.final_error = err;
    }

    /// Records an event at `t = step * dt`; returns `(k, iet, iet_steps)` of the event
    /// (`iet` NaN and `iet_steps` 0 for k = 0).
    #[inline]
    pub fn event(&mut self, t: f64, step: u64) -> (u64, f64, u64) {
        let k = self.events;
        let (iet, iet_steps) = if k == 0 {
            (f64::NAN, 0)
        } else {
            (t - self.last_t, step - self.last_step)
        };
        if k > 0 {
            self.iet_min = self.iet_min.min(iet);
            self.iet_max = self.iet_max.max(iet);
        }
        self.events += 1;
        self.last_t = t;
        self.last_step = step;
        (k, iet, iet_steps)
    }
}

/// Builds the summary from the statistics (and the event log, for the median).
pub(crate) fn summarize(
    stats: &[FollowerStats],
    events: Option<&EventLog>,
    steps: usize,
    tail_count: usize,
    dt: f64,
) -> Summary {
    let n = stats.len();
    let mut iets: Vec<Vec<f64>> = std::vec![Vec::new(); n];
    if let Some(ev) = events {
        for (q, &a) in ev.agent.iter().enumerate() {
            if ev.k[q] > 0 {
                iets[a as usize - 1].push(ev.iet[q]);
            }
        }
    }
    let ticks = (steps + 1) as f64;
    let mut s = Summary::default();
    for (i, st) in stats.iter().enumerate() {
        let ev = st.events;
        s.agent.push((i + 1) as u32);
        s.events.push(ev);
        s.events_per_step.push(if steps == 0 {
            f64::NAN
        } else {
            ev.saturating_sub(1) as f64 / steps as f64
        });
        let (lo, hi) = if ev >= 2 {
            (st.iet_min, st.iet_max)
        } else {
            (f64::NAN, f64::NAN)
        };
        s.iet_min.push(lo);
        s.iet_max.push(hi);
        s.iet_median.push(median(&mut iets[i]));
        s.settling_time.push(match st.last_violation {
            None => 0.0,
            Some(k) if k >= steps => f64::NAN,
            Some(k) => (k + 1) as f64 * dt,
        });
        s.final_error.push(st.final_error);
        s.rms_error.push((st.sum_e2 / ticks).sqrt());
        s.rms_error_tail.push(if tail_count > 0 {
            (st.sum_e2_tail / tail_count as f64).sqrt()
        } else {
            f64::NAN
        });
        s.control_effort.push(st.effort);
    }
    s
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
