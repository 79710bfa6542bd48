//! One instant of a located run (a child of `located.rs`): who fires, the updates, the
//! cascade of the broadcasts seen at once, the gaps' restart and the Zeno checks.

use std::vec::Vec;

use super::Run;
use crate::local::{
    LeaderView, LocalInput, LocalMemory, LocalScratch, local_control, local_signal,
};
use crate::real::norm;
use crate::rule::{Rule, SignalMode};
use crate::sim::central_law::{Solve, central_controls};
use crate::sim::events::OnZeno;
use crate::sim::kernels::{DYNAMIC_M, Published, log_events};
use crate::sim::probe::Held;
use crate::sim::scenario::Law;
use crate::sim::zeno::{ZenoHit, ZenoWatch};
use crate::trigger::{Decision, Reason};

impl Run<'_> {
    /// The instant at `t`: every follower whose trigger fires (at `init`: all) updates;
    /// under a centralized law from all states now, under `local` from the broadcasts
    /// before the round; rounds repeat (the broadcasts seen at once) until no one else
    /// fires, each follower at most once. Then the gaps restart and the Zeno checks run.
    /// The Zeno finding that ends the run, if any (`regularize` handles its own).
    pub(super) fn instant(&mut self, init: bool) -> Option<ZenoHit> {
        let (sc, t, m) = (self.sc, self.t, self.m);
        self.fired_now.fill(false);
        let mut hits: Vec<ZenoHit> = Vec::new();
        loop {
            let held = held!(self);
            self.probe.eval(sc, &held, t, &self.y, !init);
            let mut any = false;
            for i in 0..self.n {
                self.decisions[i].fired = false;
                if self.fired_now[i] {
                    continue;
                }
                let p = sc.trigger(i);
                let reason = if init {
                    Reason::Init
                } else {
                    p.reason(t - self.t_last[i], self.probe.g[i], self.min_eff[i])
                };
                if reason == Reason::None {
                    continue;
                }
                let reason = if self.pending_zeno[i] {
                    self.pending_zeno[i] = false;
                    Reason::Zeno
                } else {
                    reason
                };
                let s = &self.probe.s[i * m..(i + 1) * m];
                self.decisions[i] = if init {
                    Decision {
                        fired: true,
                        reason,
                        signal: match p.mode() {
                            SignalMode::Level => norm(s),
                            SignalMode::Gap => 0.0,
                        },
                        g: 0.0,
                        threshold: 0.0,
                    }
                } else {
                    Decision {
                        fired: true,
                        reason,
                        signal: self.probe.signal[i],
                        g: self.probe.g[i],
                        threshold: self.probe.threshold[i],
                    }
                };
                any = true;
            }
            if !any {
                break;
            }
            self.update_controls();
            let step = ((t / sc.dt).floor() as u64).min(sc.steps as u64);
            for i in 0..self.n {
                if self.decisions[i].fired {
                    let st = &self.stats[i];
                    let iet = if st.events == 0 {
                        f64::NAN
                    } else {
                        t - st.last_t
                    };
                    hits.extend(self.watch.event(i, t, iet));
                    self.t_last[i] = t;
                    self.fired_now[i] = true;
                }
            }
            log_events(
                m,
                0,
                (t, step as usize),
                &self.decisions,
                &mut self.stats,
                &self.u,
                self.events.as_mut(),
            );
            if init {
                break;
            }
        }
        // The gaps restart from the signals after all of the instant's broadcasts.
        let held = held!(self);
        self.probe.eval_g(sc, &held, t, &self.y);
        for i in 0..self.n {
            if self.fired_now[i] {
                let r = i * m..(i + 1) * m;
                self.s_ref[r.clone()].copy_from_slice(&self.probe.s[r]);
            }
        }
        let held = held!(self);
        self.probe.eval_g(sc, &held, t, &self.y);
        self.g_prev.copy_from_slice(&self.probe.g);
        for i in 0..self.n {
            self.watching[i] = self.watched(i);
        }
        for i in 0..self.n {
            let periodic = matches!(sc.trigger(i).rule(), Rule::Periodic { .. });
            if self.fired_now[i] && !periodic && self.min_eff[i] == 0.0 && self.g_prev[i] >= 0.0 {
                hits.push(ZenoWatch::continuous(i, t));
            }
        }
        self.refresh_rates();
        hits.sort_by_key(|h| h.agent);
        hits.dedup_by_key(|h| h.agent);
        if self.p.on_zeno == OnZeno::Regularize {
            for h in hits {
                let i = h.agent - 1;
                self.min_eff[i] = self.min_eff[i].max(self.p.zeno_dwell);
                self.pending_zeno[i] = true;
                self.watch.reset(i);
                self.watching[i] = self.watched(i);
            }
            return None;
        }
        hits.first().copied()
    }

    /// New controls (and under `local` broadcasts) of the followers that fire in this
    /// round, from the probe's values at the instant.
    pub(super) fn update_controls(&mut self) {
        let (sc, m) = (self.sc, self.m);
        let decisions = &self.decisions;
        let fired = |i: usize| decisions[i].fired;
        if sc.law != Law::Local {
            let lu = self.lu.as_ref().expect("centralized laws keep an LU of H");
            let solve = Solve {
                lu,
                rhs: self.rhs.as_mut_slice(),
            };
            central_controls(
                sc,
                m,
                solve,
                &self.probe.sigma,
                &self.probe.f,
                fired,
                &mut self.u,
            );
            return;
        }
        self.next_published.copy_from_slice(&self.published);
        let (x, probe) = (&self.y, &self.probe);
        for i in (0..self.n).filter(|&i| fired(i)) {
            let r = i * m..(i + 1) * m;
            let a = (i + 1) * m..(i + 2) * m;
            let law = sc.local_law(i);
            let leader = (law.pin() > 0.0).then_some(LeaderView {
                x0: &x[..m],
                v0: &probe.f[..m],
            });
            let input = LocalInput {
                t: self.t,
                x: &x[a.clone()],
                xdot: &probe.xdot[a.clone()],
                alpha: &sc.offsets[r.clone()],
                leader,
                init: false,
                time_threshold: None,
            };
            let (sg, rest) = self.local_scratch.split_at_mut(m);
            let (sgd, rest) = rest.split_at_mut(m);
            let (s, rest) = rest.split_at_mut(m);
            let (sd, rest) = rest.split_at_mut(m);
            let (rv, rx) = rest.split_at_mut(m);
            let mut scratch = LocalScratch {
                sigma: sg,
                sigma_dot: sgd,
                s,
                s_dot: sd,
                ref_v: rv,
                ref_x: rx,
            };
            let nbrs = Published::<DYNAMIC_M>::of(sc, i, &self.published);
            local_signal(&law, &mut scratch, &nbrs, &input);
            let (bx, bv) = self.next_published[2 * m * i..2 * m * (i + 1)].split_at_mut(m);
            let mut unused = [0.0; 0];
            let mem = LocalMemory {
                u: &mut self.u[r],
                s_ref: &mut unused,
                bx,
                bv,
            };
            let f_i = &probe.f[a];
            local_control(&law, mem, &mut scratch, &input, |_, _, out| {
                out.copy_from_slice(f_i)
            });
        }
        core::mem::swap(&mut self.published, &mut self.next_published);
    }
}
