//! Run outputs as columns (struct of arrays): trajectory, event log, per-follower summary
//! (README, Data). Missing values (the leader's e, sigma and u; `iet` at k = 0) are NaN
//! here, and `iet_steps` at k = 0 is 0; the Python layer turns them into nulls.

use std::vec::Vec;

use super::event_columns::EventColumns;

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
/// (the events of a grid time in agent order, grid times in order). The log a run writes
/// ([`EventColumns`]) with its indices widened to u64 and its times filled in
/// ([`EventLog::widened`]).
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

impl EventLog {
    /// The log `cols` with every column widened and the times filled in
    /// ([`EventColumns::times`]).
    pub fn widened(cols: EventColumns, dt: f64) -> EventLog {
        let (t, iet) = cols.times(dt, None);
        let wide = |v: Vec<u32>| v.into_iter().map(u64::from).collect();
        EventLog {
            agent: cols.agent,
            k: wide(cols.k),
            step: wide(cols.step),
            t,
            iet,
            iet_steps: wide(cols.iet_steps),
            reason: cols.reason,
            s: cols.s,
            g: cols.g,
            u: cols.u,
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

/// Everything a run produces; `E` is its event log: [`EventLog`] from [`run`](super::run)
/// and the sweeps, [`EventColumns`] (the log as the run wrote it) from
/// [`run_columns`](super::run_columns).
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutput<E = EventLog> {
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
    pub events: Option<E>,
    /// The per-follower summary.
    pub summary: Summary,
    /// A located run that stopped at a Zeno follower (`on_zeno = "stop"`): which, when,
    /// and its events' estimated accumulation time.
    pub zeno: Option<super::zeno::ZenoHit>,
}

impl SimOutput<EventColumns> {
    /// The output with its event log widened ([`EventLog::widened`]).
    pub fn into_wide(self) -> SimOutput {
        let dt = self.dt;
        SimOutput {
            m: self.m,
            n: self.n,
            dt,
            steps: self.steps,
            trajectory: self.trajectory,
            events: self.events.map(|e| EventLog::widened(e, dt)),
            summary: self.summary,
            zeno: self.zeno,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;

    #[test]
    fn a_widened_log_keeps_every_value() {
        let mut cols = EventColumns::default();
        cols.u.push(Vec::new());
        cols.agent.extend([1, 1]);
        cols.k.extend([0, 1]);
        cols.step.extend([0, 3]);
        cols.iet_steps.extend([0, 3]);
        cols.reason.extend([0, 1]);
        cols.s.extend([0.5, 0.25]);
        cols.g.extend([0.0, 1.0]);
        cols.u[0].extend([2.0, -2.0]);
        let ev = EventLog::widened(cols, 0.1);
        assert_eq!(
            (ev.agent, ev.k, ev.step, ev.iet_steps),
            (vec![1, 1], vec![0, 1], vec![0, 3], vec![0, 3])
        );
        // 3 * 0.1 in f64, not 0.3.
        assert_eq!(ev.t[1].to_bits(), 0.30000000000000004f64.to_bits());
        assert!(ev.iet[0].is_nan() && ev.iet[1] == ev.t[1]);
        assert_eq!(
            (ev.reason, ev.s, ev.g, ev.u),
            (
                vec![0, 1],
                vec![0.5, 0.25],
                vec![0.0, 1.0],
                vec![vec![2.0, -2.0]]
            )
        );
    }
}
