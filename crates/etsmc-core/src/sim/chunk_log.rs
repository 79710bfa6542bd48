//! A chunk's staging buffer for one tick of a parallel `local` run's events
//! (benchmarks/README.md, "The event log's staging"): the tick writes each event as one
//! packed row (one write stream, where the log's columns are seven), and the merge,
//! which runs while the next RK4 step does, transposes the rows of every chunk into the
//! log's columns in chunk order.

use std::vec::Vec;

use super::event_columns::{EventColumns, EventSink};

/// One staged event: the log's columns of a row but its step (the tick's, kept once
/// per buffer) and the control's components after the first. 40 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    agent: u32,
    k: u32,
    iet_steps: u32,
    reason: u8,
    s: f64,
    g: f64,
    u0: f64,
}

/// The events of one chunk of followers at one grid step, as rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct ChunkLog {
    /// State dimension.
    m: usize,
    /// The grid index of every row (a buffer holds one tick).
    step: u32,
    rows: Vec<Row>,
    /// `u[1..m]` of every row, `m - 1` values each (empty at m = 1).
    u_rest: Vec<f64>,
}

impl ChunkLog {
    /// An empty buffer with room for `rows` events of dimension `m` (it grows beyond).
    pub(crate) fn with_capacity(m: usize, rows: usize) -> Self {
        Self {
            m,
            step: 0,
            rows: Vec::with_capacity(rows),
            u_rest: Vec::with_capacity(rows * m.saturating_sub(1)),
        }
    }

    /// Empties the buffer for the tick at grid index `step`, keeping its room.
    pub(crate) fn start(&mut self, step: u32) {
        self.step = step;
        self.rows.clear();
        self.u_rest.clear();
    }

    /// Appends the rows of `parts` to the sampled log `log` in their order (one copy of
    /// each value), part by part and column by column: a part's rows (at most a chunk's,
    /// 40 KB at m = 1) stay in the cache while each column takes its values.
    pub(crate) fn append_to(log: &mut EventColumns, parts: &[ChunkLog]) {
        debug_assert!(log.own.is_none(), "a sampled log");
        for p in parts {
            let rows = &p.rows;
            log.agent.extend(rows.iter().map(|r| r.agent));
            log.k.extend(rows.iter().map(|r| r.k));
            log.step.extend(core::iter::repeat_n(p.step, rows.len()));
            log.iet_steps.extend(rows.iter().map(|r| r.iet_steps));
            log.reason.extend(rows.iter().map(|r| r.reason));
            log.s.extend(rows.iter().map(|r| r.s));
            log.g.extend(rows.iter().map(|r| r.g));
            if let Some((first, rest)) = log.u.split_first_mut() {
                first.extend(rows.iter().map(|r| r.u0));
                let width = p.m - 1;
                for (c, col) in rest.iter_mut().enumerate() {
                    col.extend(p.u_rest.iter().skip(c).step_by(width));
                }
            }
        }
    }
}

impl EventSink for ChunkLog {
    #[inline(always)]
    fn push(
        &mut self,
        agent: u32,
        (k, step, iet_steps): (u32, u32, u32),
        _: (f64, f64),
        reason: u8,
        (s, g): (f64, f64),
        u: &[f64],
    ) {
        debug_assert_eq!(step, self.step, "a buffer holds one tick");
        debug_assert_eq!(u.len(), self.m);
        self.rows.push(Row {
            agent,
            k,
            iet_steps,
            reason,
            s,
            g,
            u0: u[0],
        });
        if self.m > 1 {
            self.u_rest.extend_from_slice(&u[1..]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;

    /// Stages rows `(agent, k)` of dimension `m` at `step`; the other values number the
    /// rows (`q` = `first + index`): iet_steps q, reason q, s q, g -q, u[c] = 10 q + c.
    fn staged(m: usize, step: u32, first: u32, agents: &[u32], room: usize) -> ChunkLog {
        let mut p = ChunkLog::with_capacity(m, room);
        p.start(step);
        for (i, &a) in agents.iter().enumerate() {
            let q = first + i as u32;
            let x = f64::from(q);
            let u: Vec<f64> = (0..m).map(|c| 10.0 * x + c as f64).collect();
            p.push(a, (q, step, q), (0.0, 0.0), q as u8, (x, -x), &u);
        }
        p
    }

    /// The log the same rows pushed one by one into the columns make.
    fn direct(m: usize, parts: &[(u32, u32, &[u32])]) -> EventColumns {
        let mut ev = EventColumns::new(m, false);
        for &(step, first, agents) in parts {
            for (i, &a) in agents.iter().enumerate() {
                let q = first + i as u32;
                let x = f64::from(q);
                let u: Vec<f64> = (0..m).map(|c| 10.0 * x + c as f64).collect();
                ev.push(a, (q, step, q), (0.0, 0.0), q as u8, (x, -x), &u);
            }
        }
        ev
    }

    #[test]
    fn the_merge_transposes_the_rows_in_part_order() {
        for m in [1, 3] {
            let parts = [
                staged(m, 7, 0, &[1, 3], 2),
                staged(m, 7, 2, &[], 2),
                staged(m, 7, 2, &[1025, 1026, 2047], 3),
            ];
            let mut ev = direct(m, &[(6, 100, &[4])]);
            ChunkLog::append_to(&mut ev, &parts);
            let expected = direct(
                m,
                &[(6, 100, &[4]), (7, 0, &[1, 3]), (7, 2, &[1025, 1026, 2047])],
            );
            assert_eq!(ev, expected, "m = {m}");
            // Independently of `direct`: the columns a reader sees.
            assert_eq!(ev.agent, [4, 1, 3, 1025, 1026, 2047]);
            assert_eq!(ev.step, [6, 7, 7, 7, 7, 7]);
            assert_eq!(ev.k, [100, 0, 1, 2, 3, 4]);
            assert_eq!(ev.g, [-100.0, 0.0, -1.0, -2.0, -3.0, -4.0]);
            assert_eq!(
                ev.u[m - 1],
                [1000.0, 0.0, 10.0, 20.0, 30.0, 40.0].map(|v| v + (m - 1) as f64)
            );
        }
    }

    #[test]
    fn a_buffer_that_outgrows_its_room_mid_tick_keeps_every_row() {
        // Room for 2 rows, 5 staged: the buffer grows while the tick writes it.
        let agents = [2, 4, 6, 8, 10];
        let p = staged(2, 3, 0, &agents, 2);
        assert_eq!(p.rows.len(), 5);
        let mut ev = EventColumns::new(2, false);
        ChunkLog::append_to(&mut ev, &[p]);
        assert_eq!(ev, direct(2, &[(3, 0, &agents)]));
        assert_eq!(ev.u[1], [1.0, 11.0, 21.0, 31.0, 41.0]);
    }

    #[test]
    fn a_restarted_buffer_holds_only_its_new_tick() {
        let mut p = staged(2, 3, 0, &[1, 2, 3], 4);
        p.start(4);
        assert!(p.rows.is_empty() && p.u_rest.is_empty());
        p.push(9, (5, 4, 1), (0.0, 0.0), 1, (0.5, 0.25), &[1.5, 2.5]);
        let mut ev = EventColumns::new(2, false);
        ChunkLog::append_to(&mut ev, &[p]);
        let mut expected = EventColumns::new(2, false);
        expected.push(9, (5, 4, 1), (0.0, 0.0), 1, (0.5, 0.25), &[1.5, 2.5]);
        assert_eq!(ev, expected);
        assert_eq!(vec![ev.s[0], ev.g[0], ev.u[1][0]], [0.5, 0.25, 2.5]);
    }
}
