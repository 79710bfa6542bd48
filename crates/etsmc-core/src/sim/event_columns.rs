//! The event log as a run writes it (README, Data; benchmarks/README.md, "Where the event
//! log's time goes"): 41 bytes per event at m = 1 for a sampled run, whose event times
//! are not stored but are `step * dt` ([`grid_time`]), the same expression the harness
//! computes a grid time with, so the same bits. `EventLog` (`record.rs`) is the same log
//! with every column widened and the times filled in.

use std::format;
use std::vec;
use std::vec::Vec;

use rayon::prelude::*;

use super::error::SimError;
use super::threads::on_threads;

/// A sampled run's time at grid index `step`: `step * dt`, as the harness's tick
/// computes it (`k as f64 * dt`; an integer below 2^53 is exact in f64, so the same bits
/// whatever integer type holds it).
#[inline]
pub fn grid_time(step: u32, dt: f64) -> f64 {
    f64::from(step) * dt
}

/// A piece of the times being computed: `t` and `iet` rows.
type Outs<'a> = (&'a mut [f64], &'a mut [f64]);
/// The same rows of `step` and `iet_steps`.
type Ins<'a> = (&'a [u32], &'a [u32]);

/// The most steps a run that keeps its event log takes, 2^32 - 2: the log's grid indices
/// and event counts are u32, a follower's event index `k` is at most `steps`, and the
/// summary reads the step after a logged one (`step + 1`), which must fit too.
pub const LOG_STEPS_MAX: usize = u32::MAX as usize - 1;

/// Refuses a run of `steps` steps that keeps its event log when its indices would not
/// fit the log's u32 columns (never truncated).
pub(crate) fn check_log_steps(steps: usize) -> Result<(), SimError> {
    if steps > LOG_STEPS_MAX {
        return Err(SimError::config(
            "simulation.record",
            format!(
                "the event log takes runs of at most {LOG_STEPS_MAX} steps (its step and k columns are u32), got t_end / dt = {steps} steps; record = \"summary\" has no such limit"
            ),
        ));
    }
    Ok(())
}

/// The times of a located run's events (off the grid, so kept as computed).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OwnTimes {
    /// Event time.
    pub t: Vec<f64>,
    /// Inter-event time (NaN for k = 0).
    pub iet: Vec<f64>,
}

/// The event log as the run writes it: one row per event of a follower, in the order of
/// `(step, agent)` for a sampled run (the events of a grid time in agent order, grid
/// times in order). The columns of [`EventLog`](super::EventLog), without `t` and `iet` for a sampled run
/// ([`EventColumns::times`] computes them) and with u32 indices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventColumns {
    /// Follower (1..N).
    pub agent: Vec<u32>,
    /// Event index per follower (0 = the initial sample).
    pub k: Vec<u32>,
    /// Grid index of the event (a sampled run's event is at `t = step * dt`).
    pub step: Vec<u32>,
    /// Inter-event time in steps, `step - previous step` (0 for k = 0).
    pub iet_steps: Vec<u32>,
    /// Why it fired, as [`Reason::code`](crate::Reason::code).
    pub reason: Vec<u8>,
    /// Euclidean norm of the trigger signal the rule saw (`|e_i|` or `|sigma_i|`).
    pub s: Vec<f64>,
    /// The trigger function `g` (fires when `g >= 0`; 0 at init).
    pub g: Vec<f64>,
    /// The new control, `u[c][row]`.
    pub u: Vec<Vec<f64>>,
    /// A located run's event and inter-event times; `None` for a sampled run (its
    /// times are [`grid_time`] of `step`).
    pub own: Option<OwnTimes>,
}

/// Where a pass writes the events it logs: the log's columns themselves (a sequential
/// run) or a chunk's staging buffer ([`ChunkLog`](super::chunk_log::ChunkLog)).
pub(crate) trait EventSink {
    /// Appends one event of follower `agent` (1-based) at `(t, step)`; `iet` is stored
    /// only by a located log (a sampled one derives it from `step` and `iet_steps`).
    #[allow(clippy::too_many_arguments)] // one row: the columns' values
    fn push(
        &mut self,
        agent: u32,
        idx: (u32, u32, u32),
        times: (f64, f64),
        reason: u8,
        signal: (f64, f64),
        u: &[f64],
    );
}

impl EventSink for EventColumns {
    #[inline(always)]
    fn push(
        &mut self,
        agent: u32,
        idx: (u32, u32, u32),
        times: (f64, f64),
        reason: u8,
        signal: (f64, f64),
        u: &[f64],
    ) {
        EventColumns::push(self, agent, idx, times, reason, signal, u);
    }
}

/// Bytes of one event in the log's columns: agent, k, step, iet_steps u32, reason u8,
/// s, g and `m` f64 of u; a located run's t and iet f64 besides.
pub(crate) const fn event_bytes(m: usize, located: bool) -> usize {
    33 + 8 * m + if located { 16 } else { 0 }
}

impl EventColumns {
    /// An empty log of a sampled run (`located`: of a located run, with its own times).
    pub(crate) fn new(m: usize, located: bool) -> Self {
        Self {
            u: (0..m).map(|_| Vec::new()).collect(),
            own: located.then(OwnTimes::default),
            ..Self::default()
        }
    }

    /// A sampled run's log with room for `rows` events in every column, where the
    /// allocator grants it (the room is address space: its pages are touched only as
    /// events are written); otherwise an empty log that grows as needed.
    pub(crate) fn reserved(m: usize, rows: usize) -> Self {
        let mut log = Self::new(m, false);
        let ok = log.agent.try_reserve_exact(rows).is_ok()
            && log.k.try_reserve_exact(rows).is_ok()
            && log.step.try_reserve_exact(rows).is_ok()
            && log.iet_steps.try_reserve_exact(rows).is_ok()
            && log.reason.try_reserve_exact(rows).is_ok()
            && log.s.try_reserve_exact(rows).is_ok()
            && log.g.try_reserve_exact(rows).is_ok()
            && log.u.iter_mut().all(|c| c.try_reserve_exact(rows).is_ok());
        if ok { log } else { Self::new(m, false) }
    }

    /// Appends one event of follower `agent` (1-based) at `(t, step)`; `iet` is stored
    /// only by a located log (a sampled one derives it from `step` and `iet_steps`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // one row: the columns' values
    pub(crate) fn push(
        &mut self,
        agent: u32,
        (k, step, iet_steps): (u32, u32, u32),
        (t, iet): (f64, f64),
        reason: u8,
        (s, g): (f64, f64),
        u: &[f64],
    ) {
        self.agent.push(agent);
        self.k.push(k);
        self.step.push(step);
        self.iet_steps.push(iet_steps);
        self.reason.push(reason);
        self.s.push(s);
        self.g.push(g);
        for (col, &v) in self.u.iter_mut().zip(u) {
            col.push(v);
        }
        if let Some(own) = self.own.as_mut() {
            own.t.push(t);
            own.iet.push(iet);
        }
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        self.agent.len()
    }

    /// `true` when there are no events.
    pub fn is_empty(&self) -> bool {
        self.agent.is_empty()
    }

    /// Row `q`'s inter-event time (NaN for k = 0): a located run's own; a sampled run's
    /// `t - t_previous` of the two grid times, as the harness computed it
    /// (`FollowerStats::event`), so the same bits.
    #[inline]
    pub fn iet_at(&self, q: usize, dt: f64) -> f64 {
        match &self.own {
            Some(own) => own.iet[q],
            None => grid_iet(self.step[q], self.iet_steps[q], dt),
        }
    }

    /// The event times and inter-event times (NaN for k = 0): a located log's own (a
    /// copy), computed for a sampled one ([`grid_time`] of `step` and of the previous
    /// event's step), on `threads` worker threads as a run takes them (`None`: rayon's
    /// global pool; `Some(1)`: sequential).
    pub fn times(&self, dt: f64, threads: Option<usize>) -> (Vec<f64>, Vec<f64>) {
        if let Some(own) = &self.own {
            return (own.t.clone(), own.iet.clone());
        }
        const PIECE: usize = 1 << 16;
        let rows = self.len();
        let piece = |((t, iet), (step, gap)): (Outs<'_>, Ins<'_>)| {
            for q in 0..t.len() {
                t[q] = grid_time(step[q], dt);
                iet[q] = grid_iet_at(t[q], step[q], gap[q], dt);
            }
        };
        on_threads(
            threads,
            || {
                let (mut t, mut iet) = (vec![0.0; rows], vec![0.0; rows]);
                t.par_chunks_mut(PIECE)
                    .zip(iet.par_chunks_mut(PIECE))
                    .zip(
                        self.step
                            .par_chunks(PIECE)
                            .zip(self.iet_steps.par_chunks(PIECE)),
                    )
                    .for_each(piece);
                (t, iet)
            },
            || {
                let (mut t, mut iet) = (vec![0.0; rows], vec![0.0; rows]);
                piece(((&mut t, &mut iet), (&self.step, &self.iet_steps)));
                (t, iet)
            },
        )
    }

    /// The first row at or after `from` whose `(step, agent)` is at least `key` (a
    /// sampled log's order), found by galloping from `from`.
    pub(crate) fn seek(&self, from: usize, key: (u32, u32)) -> usize {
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

/// A sampled run's inter-event time of an event at `step`, `gap` steps after the
/// previous one (NaN for `gap` 0, the initial sample).
#[inline]
fn grid_iet(step: u32, gap: u32, dt: f64) -> f64 {
    grid_iet_at(grid_time(step, dt), step, gap, dt)
}

/// [`grid_iet`] for an event whose time `t = grid_time(step, dt)` is already known.
#[inline]
pub(crate) fn grid_iet_at(t: f64, step: u32, gap: u32, dt: f64) -> f64 {
    if gap == 0 {
        f64::NAN
    } else {
        t - grid_time(step - gap, dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled log of `(step, agent)` rows, the other columns numbering the rows.
    fn log(rows: &[(u32, u32)]) -> EventColumns {
        let mut ev = EventColumns::new(1, false);
        for (q, &(step, agent)) in rows.iter().enumerate() {
            let n = q as u32;
            let x = q as f64;
            ev.push(agent, (n, step, n), (x, x), q as u8, (x, x), &[x]);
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
    fn a_sampled_logs_times_are_the_products_of_its_grid_indices() {
        // dt = 0.1 is not exact in binary: 3 * 0.1 = 0.30000000000000004 and
        // 7 * 0.1 - 3 * 0.1 = 0.4000000000000000 (rounded from the two products).
        let dt = 0.1;
        let mut ev = EventColumns::new(1, false);
        ev.push(1, (0, 0, 0), (0.0, 0.0), 0, (0.0, 0.0), &[0.0]);
        ev.push(1, (1, 3, 3), (0.0, 0.0), 1, (0.0, 0.0), &[0.0]);
        ev.push(1, (2, 7, 4), (0.0, 0.0), 1, (0.0, 0.0), &[0.0]);
        let (t, iet) = ev.times(dt, Some(2));
        assert_eq!(t[0].to_bits(), 0.0f64.to_bits());
        assert_eq!(t[1].to_bits(), 0.30000000000000004f64.to_bits());
        assert_eq!(t[2].to_bits(), 0.7000000000000001f64.to_bits());
        assert!(iet[0].is_nan());
        assert_eq!(iet[1].to_bits(), 0.30000000000000004f64.to_bits());
        assert_eq!(
            iet[2].to_bits(),
            (0.7000000000000001f64 - 0.30000000000000004).to_bits()
        );
        for q in 0..3 {
            assert_eq!(ev.iet_at(q, dt).to_bits(), iet[q].to_bits());
        }
    }

    #[test]
    fn a_located_log_keeps_its_own_times() {
        let mut ev = EventColumns::new(1, true);
        ev.push(2, (0, 0, 0), (0.0, f64::NAN), 0, (1.0, 0.0), &[0.5]);
        ev.push(2, (1, 0, 0), (0.0123, 0.0123), 1, (1.0, 0.0), &[0.5]);
        assert_eq!(ev.iet_at(1, 0.1), 0.0123);
        let (t, iet) = ev.times(0.1, None);
        assert_eq!(t, [0.0, 0.0123]);
        assert!(iet[0].is_nan() && iet[1] == 0.0123);
    }

    #[test]
    fn a_run_too_long_for_the_logs_indices_is_refused() {
        assert!(check_log_steps(LOG_STEPS_MAX).is_ok());
        let e = check_log_steps(LOG_STEPS_MAX + 1).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("simulation.record"));
        assert!(std::format!("{e}").contains("4294967295"), "{e}");
    }
}
