//! Run outputs as columns (struct of arrays): trajectory, event log, per-follower summary
//! (README, Data). Missing values (the leader's e, sigma and u; `iet` at k = 0) are NaN
//! here, and `iet_steps` at k = 0 is 0; the Python layer turns them into nulls.

use std::boxed::Box;
use std::vec;
use std::vec::Vec;

use rayon::prelude::*;

#[cfg(doc)]
use crate::trigger::Reason;

/// The recorded trajectory, long form: one row per (recorded time, agent), agent 0 the
/// leader. Vector quantities are stored one column per component.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Time of each row.
    pub t: Vec<f64>,
    /// Agent of each row (0 = leader).
    pub agent: Vec<u32>,
    /// State, `x[c][row]`.
    pub x: Vec<Vec<f64>>,
    /// Tracking error `x_i - x0 - alpha_i` (NaN on the leader's rows).
    pub e: Vec<Vec<f64>>,
    /// The sliding variable the law used (NaN on the leader's rows).
    pub sigma: Vec<Vec<f64>>,
    /// The held control (NaN on the leader's rows).
    pub u: Vec<Vec<f64>>,
}

impl Trajectory {
    pub(crate) fn new(m: usize, rows: usize) -> Self {
        let col = || (0..m).map(|_| Vec::with_capacity(rows)).collect::<Vec<_>>();
        Self {
            t: Vec::with_capacity(rows),
            agent: Vec::with_capacity(rows),
            x: col(),
            e: col(),
            sigma: col(),
            u: col(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Appends the rows of agents 0..=N at `t`: the states `x` ((N + 1) m values, the
    /// leader's first) and the followers' `e`, `sigma` and `u` (N m values each; NaN on
    /// the leader's row), all row-major. Column by column: each column is one extend.
    pub(crate) fn push_instant(&mut self, t: f64, x: &[f64], e: &[f64], sigma: &[f64], u: &[f64]) {
        let m = self.x.len();
        let n = e.len() / m;
        self.t.extend(core::iter::repeat_n(t, n + 1));
        self.agent.extend(0..=n as u32);
        if m == 1 {
            // The columns are the buffers themselves.
            self.x[0].extend_from_slice(x);
            for (col, src) in [
                (&mut self.e[0], e),
                (&mut self.sigma[0], sigma),
                (&mut self.u[0], u),
            ] {
                col.push(f64::NAN);
                col.extend_from_slice(src);
            }
            return;
        }
        for c in 0..m {
            self.x[c].extend((0..=n).map(|a| x[a * m + c]));
            for (col, src) in [
                (&mut self.e[c], e),
                (&mut self.sigma[c], sigma),
                (&mut self.u[c], u),
            ] {
                col.push(f64::NAN);
                col.extend((0..n).map(|i| src[i * m + c]));
            }
        }
    }
}

/// The event log: one row per event of a follower, in the order of `(step, agent)`
/// (the events of a grid time in agent order, grid times in order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventLog {
    /// Follower (1..N).
    pub agent: Vec<u32>,
    /// Event index per follower (0 = the initial sample).
    pub k: Vec<u64>,
    /// Grid index of the event: `t = step * dt` (exact, unlike `t / dt`).
    pub step: Vec<u64>,
    /// Event time.
    pub t: Vec<f64>,
    /// Inter-event time (NaN for k = 0).
    pub iet: Vec<f64>,
    /// Inter-event time in steps, `step - previous step` (0 for k = 0, where it is
    /// undefined: events of one follower are at least one step apart, so 0 is never a
    /// real value).
    pub iet_steps: Vec<u64>,
    /// Why it fired, as [`Reason::code`](crate::Reason::code) (0 init, 1 trigger,
    /// 2 heartbeat, 3 zeno; [`Reason::from_code`](crate::Reason::from_code) reads it back): the column the frame's categories index.
    pub reason: Vec<u8>,
    /// Euclidean norm of the trigger signal the rule saw (`|e_i|` or `|sigma_i|`).
    pub s: Vec<f64>,
    /// The trigger function `g` (fires when `g >= 0`; 0 at init).
    pub g: Vec<f64>,
    /// The new control, `u[c][row]`.
    pub u: Vec<Vec<f64>>,
}

/// Bytes of one event in the log's columns: agent u32, k, step, iet_steps u64, t, iet,
/// s, g f64, reason u8, and `m` f64 of u.
pub(crate) const fn event_bytes(m: usize) -> usize {
    61 + 8 * m
}

impl EventLog {
    pub(crate) fn new(m: usize) -> Self {
        Self {
            u: (0..m).map(|_| Vec::new()).collect(),
            ..Self::default()
        }
    }

    /// A log with room for `rows` events in every column, where the allocator grants it
    /// (the room is address space: its pages are touched only as events are written);
    /// otherwise an empty log that grows as needed.
    pub(crate) fn reserved(m: usize, rows: usize) -> Self {
        let mut log = Self::new(m);
        let ok = log.agent.try_reserve_exact(rows).is_ok()
            && log.k.try_reserve_exact(rows).is_ok()
            && log.step.try_reserve_exact(rows).is_ok()
            && log.t.try_reserve_exact(rows).is_ok()
            && log.iet.try_reserve_exact(rows).is_ok()
            && log.iet_steps.try_reserve_exact(rows).is_ok()
            && log.reason.try_reserve_exact(rows).is_ok()
            && log.s.try_reserve_exact(rows).is_ok()
            && log.g.try_reserve_exact(rows).is_ok()
            && log.u.iter_mut().all(|c| c.try_reserve_exact(rows).is_ok());
        if ok { log } else { Self::new(m) }
    }

    /// Empties the log, keeping its room.
    pub(crate) fn clear(&mut self) {
        self.agent.clear();
        self.k.clear();
        self.step.clear();
        self.t.clear();
        self.iet.clear();
        self.iet_steps.clear();
        self.reason.clear();
        self.s.clear();
        self.g.clear();
        self.u.iter_mut().for_each(Vec::clear);
    }

    /// Appends the rows of `parts` in their order (one copy of each value), column by
    /// column: the columns on rayon's threads when `parallel`, else one after another.
    /// The rows and their order are the same either way.
    pub(crate) fn extend_from(&mut self, parts: &[EventLog], parallel: bool) {
        fn cat<T: Copy + Send + Sync>(
            col: &mut Vec<T>,
            parts: &[EventLog],
            of: impl Fn(&EventLog) -> &[T],
        ) {
            for p in parts {
                col.extend_from_slice(of(p));
            }
        }
        type Task<'t> = Box<dyn FnOnce() + Send + 't>;
        let EventLog {
            agent,
            k,
            step,
            t,
            iet,
            iet_steps,
            reason,
            s,
            g,
            u,
        } = self;
        let mut tasks: Vec<Task<'_>> = vec![
            Box::new(|| cat(t, parts, |p| &p.t)),
            Box::new(|| cat(iet, parts, |p| &p.iet)),
            Box::new(|| cat(s, parts, |p| &p.s)),
            Box::new(|| cat(g, parts, |p| &p.g)),
            Box::new(|| cat(k, parts, |p| &p.k)),
            Box::new(|| cat(step, parts, |p| &p.step)),
            Box::new(|| cat(iet_steps, parts, |p| &p.iet_steps)),
            Box::new(|| {
                cat(agent, parts, |p| &p.agent);
                cat(reason, parts, |p| &p.reason);
            }),
        ];
        for (c, col) in u.iter_mut().enumerate() {
            tasks.push(Box::new(move || cat(col, parts, |p| &p.u[c])));
        }
        if parallel {
            tasks.into_par_iter().for_each(|task| task());
        } else {
            tasks.into_iter().for_each(|task| task());
        }
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there are no events.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The first row at or after `from` whose `(step, agent)` is at least `key` (the
    /// log's order), found by galloping from `from`.
    pub(crate) fn seek(&self, from: usize, key: (u64, u32)) -> usize {
        let below = |q: usize| (self.step[q], self.agent[q]) < key;
        let len = self.len();
        let (mut lo, mut width) = (from, 1);
        while lo + width <= len && below(lo + width - 1) {
            lo += width;
            width *= 2;
        }
        // Rows before `lo` are below `key`; the first that is not is before `hi`.
        let mut hi = (lo + width).min(len);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if below(mid) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// Per-follower summary (README, Data), one entry per follower, in order 1..N.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Follower (1..N).
    pub agent: Vec<u32>,
    /// Number of events, the initial sample included.
    pub events: Vec<u64>,
    /// Events after the initial sample divided by the number of steps (1.0 = every step).
    pub events_per_step: Vec<f64>,
    /// Smallest inter-event time (NaN with fewer than two events).
    pub iet_min: Vec<f64>,
    /// Median inter-event time (NaN with fewer than two events or without an event log).
    pub iet_median: Vec<f64>,
    /// Largest inter-event time.
    pub iet_max: Vec<f64>,
    /// First grid time after which `|e_i| <= settle_tol` for the rest of the run
    /// (NaN when it never settles).
    pub settling_time: Vec<f64>,
    /// `|e_i(t_end)|`.
    pub final_error: Vec<f64>,
    /// RMS of `|e_i|` over all grid times.
    pub rms_error: Vec<f64>,
    /// RMS of `|e_i|` over the grid times in the second half of the run.
    pub rms_error_tail: Vec<f64>,
    /// `integral |u_i| dt` (Euclidean norm for m > 1; exact for the held control).
    pub control_effort: Vec<f64>,
}

/// Everything a run produces.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutput {
    /// State dimension.
    pub m: usize,
    /// Number of followers.
    pub n: usize,
    /// Step.
    pub dt: f64,
    /// Steps completed.
    pub steps: usize,
    /// The trajectory, if recorded.
    pub trajectory: Option<Trajectory>,
    /// The event log, if recorded.
    pub events: Option<EventLog>,
    /// The per-follower summary.
    pub summary: Summary,
    /// A located run that stopped at a Zeno follower (`on_zeno = "stop"`): which, when,
    /// and its events' estimated accumulation time.
    pub zeno: Option<super::zeno::ZenoHit>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log of `(step, agent)` rows, the other columns numbering the rows.
    fn log(rows: &[(u64, u32)]) -> EventLog {
        let mut ev = EventLog::new(1);
        for (q, &(step, agent)) in rows.iter().enumerate() {
            ev.agent.push(agent);
            ev.step.push(step);
            ev.k.push(q as u64);
            ev.t.push(q as f64);
            ev.iet.push(q as f64);
            ev.iet_steps.push(q as u64);
            ev.reason.push(q as u8);
            ev.s.push(q as f64);
            ev.g.push(q as f64);
            ev.u[0].push(q as f64);
        }
        ev
    }

    #[test]
    fn seek_finds_the_first_row_at_or_after_a_key() {
        let rows = [(0, 1), (0, 2), (0, 5), (1, 2), (1, 4), (3, 1), (3, 7)];
        let ev = log(&rows);
        for from in 0..=rows.len() {
            for step in 0..5 {
                for agent in 0..9 {
                    // The linear scan it must agree with.
                    let expected = (from..rows.len())
                        .find(|&q| rows[q] >= (step, agent))
                        .unwrap_or(rows.len());
                    assert_eq!(
                        ev.seek(from, (step, agent)),
                        expected,
                        "{from} {step} {agent}"
                    );
                }
            }
        }
        assert_eq!(log(&[]).seek(0, (0, 1)), 0);
    }

    #[test]
    fn extend_from_appends_the_parts_in_order_on_any_thread() {
        let parts = [log(&[(2, 1), (2, 3)]), log(&[]), log(&[(2, 9)])];
        for parallel in [false, true] {
            let mut ev = log(&[(1, 4)]);
            ev.extend_from(&parts, parallel);
            assert_eq!(ev.agent, [4, 1, 3, 9]);
            assert_eq!(ev.step, [1, 2, 2, 2]);
            // Every column moved with its rows.
            assert_eq!(ev.k, [0, 0, 1, 0]);
            assert_eq!(ev.reason, [0, 0, 1, 0]);
            assert_eq!(ev.u[0], [0.0, 0.0, 1.0, 0.0]);
            assert_eq!(ev.iet_steps, ev.k);
            assert!(ev.t == ev.iet && ev.s == ev.g && ev.g == ev.u[0]);
        }
    }
}
