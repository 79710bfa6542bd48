//! Running per-follower statistics and the summary (README, Data).

use std::vec;
use std::vec::Vec;

use rayon::prelude::*;

use super::chunks::CHUNK;

use super::event_columns::{EventColumns, grid_iet_at, grid_time};
use super::record::Summary;

/// What the harness accumulates for one follower while it runs (O(1) memory: 80 bytes,
/// updated at every tick, so kept to what the summary and the event log read).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FollowerStats {
    pub events: u64,
    pub last_t: f64,
    /// Grid index of the last event.
    pub last_step: u64,
    pub iet_min: f64,
    pub iet_max: f64,
    /// One more than the last grid index at which `|e| > settle_tol` (0: none yet), one
    /// word written per violating tick.
    pub violated_until: usize,
    pub sum_e2: f64,
    pub sum_e2_tail: f64,
    pub effort: f64,
    pub final_error: f64,
}

// The size the comment above states (one follower's bytes read and written per tick).
#[cfg(target_pointer_width = "64")]
const _: () = assert!(core::mem::size_of::<FollowerStats>() == 80);

impl Default for FollowerStats {
    fn default() -> Self {
        Self {
            events: 0,
            last_t: 0.0,
            last_step: 0,
            iet_min: f64::INFINITY,
            iet_max: f64::NEG_INFINITY,
            violated_until: 0,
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
            self.violated_until = k + 1;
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
            // `f64::min` and `max` without their NaN handling: `iet` is never NaN here
            // (two finite times), nor are the running extremes (they start at +-inf).
            if iet < self.iet_min {
                self.iet_min = iet;
            }
            if iet > self.iet_max {
                self.iet_max = iet;
            }
        }
        self.events += 1;
        self.last_t = t;
        self.last_step = step;
        (k, iet, iet_steps)
    }
}

/// How the median reads the event log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LogOrder {
    /// The grid harness's `(step, agent)` order: chunk by chunk of followers, on rayon's
    /// threads when `parallel`.
    Grid { parallel: bool },
    /// Any order (located events: several instants share a step): one pass.
    Any,
}

/// Builds the summary from the statistics (and the event log, for the median).
pub(crate) fn summarize(
    stats: &[FollowerStats],
    events: Option<&EventColumns>,
    steps: usize,
    tail_count: usize,
    dt: f64,
    order: LogOrder,
) -> Summary {
    let medians = events.map(|log| match order {
        LogOrder::Grid { parallel } => medians(stats, log, dt, parallel),
        LogOrder::Any => medians_any_order(stats.len(), log, dt),
    });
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
        s.iet_median
            .push(medians.as_ref().map_or(f64::NAN, |v| v[i]));
        s.settling_time.push(match st.violated_until {
            0 => 0.0,
            v if v > steps => f64::NAN,
            v => v as f64 * dt,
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

/// The median inter-event time of every follower, from the log: chunk by chunk of
/// [`CHUNK`] followers, each gathering its followers' times into one buffer of its own
/// (so at most one chunk's times per thread are copied at a time).
fn medians(stats: &[FollowerStats], log: &EventColumns, dt: f64, parallel: bool) -> Vec<f64> {
    let job = |(ci, st): (usize, &[FollowerStats])| chunk_medians(log, dt, ci * CHUNK, st);
    let per_chunk: Vec<Vec<f64>> = if parallel {
        stats.par_chunks(CHUNK).enumerate().map(job).collect()
    } else {
        stats.chunks(CHUNK).enumerate().map(job).collect()
    };
    per_chunk.concat()
}

/// The median inter-event time of each of `n` followers from a log in any order.
fn medians_any_order(n: usize, log: &EventColumns, dt: f64) -> Vec<f64> {
    let mut per: Vec<Vec<i64>> = vec![Vec::new(); n];
    for (q, &a) in log.agent.iter().enumerate() {
        if log.k[q] > 0 {
            per[a as usize - 1].push(order_key(log.iet_at(q, dt)));
        }
    }
    per.iter_mut().map(|v| median(v)).collect()
}

/// The medians of followers `i0..i0 + st.len()` of a sampled log: their rows, found by
/// seeking in its `(step, agent)` order (at each step, the chunk's rows are one run),
/// gathered follower by follower as [`order_key`]s.
fn chunk_medians(log: &EventColumns, dt: f64, i0: usize, st: &[FollowerStats]) -> Vec<f64> {
    debug_assert!(log.own.is_none(), "a sampled log");
    // Every event of a follower after its first has an inter-event time.
    let mut start = Vec::with_capacity(st.len() + 1);
    let mut total = 0;
    for f in st {
        start.push(total);
        total += f.events.saturating_sub(1) as usize;
    }
    start.push(total);
    let mut keys = vec![0i64; total];
    let mut fill = start[..st.len()].to_vec();
    let (lo, hi) = ((i0 + 1) as u32, (i0 + st.len()) as u32);
    let (agents, steps, gaps) = (
        &log.agent[..],
        &log.step[..log.len()],
        &log.iet_steps[..log.len()],
    );
    // Reads a row's agent and steps (its inter-event time is computed from them by
    // `grid_iet_at`, the step's time once per run of rows): the fewest bytes of the log.
    let mut q = log.seek(0, (0, lo));
    while q < log.len() {
        let step = steps[q];
        if agents[q] < lo {
            // A step the seek below jumped to, which has rows of earlier chunks.
            q = log.seek(q, (step, lo));
            continue;
        }
        // Rows `q..end` are this chunk's at `step` (`q` is the first at or after
        // `(step, lo)`).
        let mut end = log.seek(q, (step, hi));
        while end < log.len() && (steps[end], agents[end]) == (step, hi) {
            end += 1;
        }
        let t = grid_time(step, dt);
        for r in q..end {
            let gap = gaps[r];
            if gap != 0 {
                let li = (agents[r] - lo) as usize;
                keys[fill[li]] = order_key(grid_iet_at(t, step, gap, dt));
                fill[li] += 1;
            }
        }
        // `step + 1` fits: a log's steps are at most `LOG_STEPS_MAX`.
        q = log.seek(end, (step + 1, lo));
    }
    (0..st.len())
        .map(|li| median(&mut keys[start[li]..start[li + 1]]))
        .collect()
}

/// `x`'s key in [`f64::total_cmp`]'s order: the same transform of its bits, so keys
/// compare as integers exactly as the values compare under `total_cmp` (and
/// [`from_order_key`] undoes it).
#[inline]
fn order_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The value of an [`order_key`] (the transform keeps the sign bit, so it is its own
/// inverse).
#[inline]
fn from_order_key(key: i64) -> f64 {
    f64::from_bits((key ^ (((key >> 63) as u64) >> 1) as i64) as u64)
}

/// The median of the values whose [`order_key`]s are `v` (reordered; NaN when empty):
/// the middle one in `total_cmp`'s order, or the mean of the two middle ones.
fn median(v: &mut [i64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let (lower, mid, _) = v.select_nth_unstable(n / 2);
    let mid = from_order_key(*mid);
    if n % 2 == 1 {
        mid
    } else {
        let below = lower.iter().copied().max().map_or(mid, from_order_key);
        0.5 * (below + mid)
    }
}

#[cfg(test)]
mod tests {
    use super::{from_order_key, median, order_key};
    use std::vec::Vec;

    fn median_of(v: &[f64]) -> f64 {
        median(&mut v.iter().map(|&x| order_key(x)).collect::<Vec<_>>())
    }

    #[test]
    fn median_of_odd_even_and_no_values() {
        assert_eq!(median_of(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_of(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median_of(&[5.0, 5.0, 1.0, 7.0, 5.0, 9.0]), 5.0);
        assert_eq!(median_of(&[-2.0, 0.5, -0.0, 0.0]), 0.0);
        assert_eq!(median_of(&[-3.0, -1.0, -2.0]), -2.0);
        assert!(median_of(&[]).is_nan());
    }

    #[test]
    fn order_keys_sort_as_total_cmp_and_round_trip() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.5,
            -f64::MIN_POSITIVE,
            -5e-324,
            -0.0,
            0.0,
            5e-324,
            0.1,
            0.30000000000000004,
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for &a in &xs {
            assert_eq!(from_order_key(order_key(a)).to_bits(), a.to_bits(), "{a}");
            for &b in &xs {
                assert_eq!(order_key(a).cmp(&order_key(b)), a.total_cmp(&b), "{a} {b}");
            }
        }
    }
}
