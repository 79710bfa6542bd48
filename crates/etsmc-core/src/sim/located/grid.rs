//! The grid of a located run (a child of `located.rs`): the statistics at every `k dt`
//! and the recorded rows, from the dense output.

use super::Run;
use crate::real::norm;
use crate::sim::probe::Held;

impl Run<'_> {
    /// Observes (and records, every `record_every`) the grid times `k dt` before
    /// `t_stop` (`inclusive`: up to it), from the step's dense output or, at `t`, the
    /// state now.
    pub(super) fn grid_until(&mut self, t_stop: f64, inclusive: bool) {
        let sc = self.sc;
        let (m, n) = (self.m, self.n);
        while self.grid <= sc.steps {
            let k = self.grid;
            let tg = k as f64 * sc.dt;
            if tg > t_stop || (tg == t_stop && !inclusive) {
                break;
            }
            if tg == self.t {
                self.ytmp.copy_from_slice(&self.y);
            } else {
                self.dense.eval(tg, &mut self.ytmp);
            }
            let tail = 2 * k >= sc.steps;
            self.tail_count += tail as usize;
            let x = &self.ytmp;
            let e = &mut self.local_scratch[..m];
            for i in 0..n {
                for c in 0..m {
                    e[c] = x[(i + 1) * m + c] - x[c] - sc.offsets[i * m + c];
                }
                self.stats[i].observe(k, norm(e), tail, sc.settle_tol);
            }
            if self.traj.is_some() && k.is_multiple_of(sc.recording.every) {
                let held = held!(self);
                self.probe.eval_g(sc, &held, tg, &self.ytmp);
                self.record(tg);
            }
            self.grid += 1;
        }
    }

    pub(super) fn record(&mut self, t: f64) {
        if let Some(tr) = self.traj.as_mut() {
            let x = &self.ytmp[..(self.n + 1) * self.m];
            tr.push_instant(t, x, &self.probe.e, &self.probe.sigma, &self.u);
        }
    }
}
