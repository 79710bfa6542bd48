//! Runs of one model stepped together: the runs of a sweep whose expressions are the same
//! (they differ only in gains, triggers, initial states, offsets, graph or `t_end`) take
//! each RK4 step as one chunk, in which the agents of one kind in all the runs are lanes
//! of one program; when the runs' leaders are the same (a leader has no control: the
//! same state under one model is the same future), one leader is stepped for all.
//! Everything else (errors, statistics, triggers, controls, events,
//! recording) is each run's own tick, as alone. The evaluator computes every lane
//! independently of the others, so each run gives the same bytes as run alone
//! ([`super::run`]). A child of the harness (it drives `Runner`s).

use std::sync::atomic::{AtomicBool, Ordering};
use std::vec;
use std::vec::Vec;

use super::{Runner, log_refusal};
use crate::real::copy_short as copy;
use crate::rule::TriggerParams;
use crate::sim::blame::{Bad, Start, own_fault};
use crate::sim::chunks::{Rates, Stepped};
use crate::sim::events::Events;
use crate::sim::failure::stopped_at_start;
use crate::sim::harness::ColumnsResult;
use crate::sim::kernels::{self, DYNAMIC_M, Plan, StageCaches};
use crate::sim::model::Model;
use crate::sim::scenario::Scenario;

/// The live runs' buffers side by side: run `j`'s states and rates at `j (N + 1) m..`,
/// its held controls at `j N m..`; the plan over all of them and the step's work area.
/// Between steps the states and rates here are the runs' own (copied out after each
/// step, changed by no tick), so only the controls are copied in again.
struct Joint {
    plan: Plan,
    /// The runs' leaders are the same (the same model and, bit for bit, the same state
    /// and rates when the batch formed): the first run's is stepped for all, and its
    /// values are copied to the others' slots after each step.
    one_leader: bool,
    /// The states and rates are still to be copied in (a new batch of live runs).
    fresh: bool,
    /// Some agent of the model is disturbed: the runs' tick disturbances are copied out.
    disturbed: bool,
    work: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
    dtick: Vec<f64>,
    xdot: Vec<f64>,
    u: Vec<f64>,
}

impl Joint {
    fn new(model: &dyn Model, m: usize, agents: usize, live: &[(usize, Runner<'_>)]) -> Joint {
        let runs = live.len();
        let na = runs * agents * m;
        let one_leader = runs > 1 && same_leaders(live, m);
        Joint {
            plan: Plan::runs(model, agents, runs, one_leader),
            one_leader,
            fresh: true,
            disturbed: (0..agents).any(|a| model.is_disturbed(a)),
            work: vec![0.0; 10 * na],
            x: vec![0.0; na],
            f: vec![0.0; na],
            dtick: vec![0.0; na],
            xdot: vec![0.0; na],
            u: vec![0.0; runs * (agents - 1) * m],
        }
    }

    /// Copies the runs' controls in, and their states and rates when `fresh`.
    fn gather(&mut self, runs: &[(usize, Runner<'_>)]) {
        for (j, (_, r)) in runs.iter().enumerate() {
            let (na, nf) = (r.x.len(), r.u.len());
            if self.fresh {
                let s = j * na..(j + 1) * na;
                self.x[s.clone()].copy_from_slice(&r.x);
                self.f[s.clone()].copy_from_slice(&r.f);
                self.dtick[s.clone()].copy_from_slice(&r.dtick);
                self.xdot[s].copy_from_slice(&r.xdot);
            }
            self.u[j * nf..(j + 1) * nf].copy_from_slice(&r.u);
        }
        self.fresh = false;
    }

    /// After a step of one leader for all the runs: the first run's leader's values in
    /// every run's slots.
    fn share_leader(&mut self, na: usize, m: usize) {
        if !self.one_leader {
            return;
        }
        for buf in [&mut self.x, &mut self.f, &mut self.dtick, &mut self.xdot] {
            let (first, rest) = buf.split_at_mut(na);
            for run in rest.chunks_exact_mut(na) {
                run[..m].copy_from_slice(&first[..m]);
            }
        }
    }

    /// Copies the stepped states and rates back out (the controls are unchanged; the
    /// tick disturbances of an undisturbed model stay 0).
    fn scatter(&self, runs: &mut [(usize, Runner<'_>)]) {
        for (j, (_, r)) in runs.iter_mut().enumerate() {
            let na = r.x.len();
            let s = j * na..(j + 1) * na;
            r.x.copy_from_slice(&self.x[s.clone()]);
            r.f.copy_from_slice(&self.f[s.clone()]);
            if self.disturbed {
                r.dtick.copy_from_slice(&self.dtick[s.clone()]);
            }
            r.xdot.copy_from_slice(&self.xdot[s]);
        }
    }
}

/// Whether the runs' leaders have the same state and rates, bit for bit: a leader has no
/// control, so under one model its future is then the same in every run.
fn same_leaders(live: &[(usize, Runner<'_>)], m: usize) -> bool {
    fn rows<'r>(r: &'r Runner<'_>, m: usize) -> [&'r [f64]; 4] {
        [&r.x[..m], &r.f[..m], &r.dtick[..m], &r.xdot[..m]]
    }
    let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    let Some((_, first)) = live.first() else {
        return false;
    };
    let first = rows(first, m);
    live.iter()
        .all(|(_, r)| rows(r, m).iter().zip(&first).all(|(a, b)| same(a, b)))
}

/// The time-only thresholds of the first run's triggers at a tick, computed once for
/// every run of the batch whose triggers are the same (`c0 + c1 exp(-beta t)` of equal
/// parameters at the same `t` is the same value: a gain sweep's runs share them).
struct SharedThresholds<'a> {
    kinds: &'a [TriggerParams<f64>],
    thresholds: Vec<f64>,
    /// Whether run `i` (of the batch's scenarios) has these triggers.
    shares: Vec<bool>,
}

impl<'a> SharedThresholds<'a> {
    fn of(scenarios: &[&'a Scenario]) -> Self {
        let kinds = scenarios.first().map_or(&[][..], |sc| sc.trigger_kinds());
        SharedThresholds {
            kinds,
            thresholds: vec![0.0; kinds.len()],
            shares: scenarios
                .iter()
                .map(|sc| sc.trigger_kinds() == kinds)
                .collect(),
        }
    }

    /// The thresholds at `t`.
    fn at(&mut self, t: f64) {
        for (tt, p) in self.thresholds.iter_mut().zip(self.kinds) {
            *tt = p.time_threshold(t);
        }
    }
}

/// Whether `a` and `b` can share a batch, given that their models are the same (the
/// caller's knowledge: [`ScenarioDesc::same_model`](crate::sim::ScenarioDesc::same_model)):
/// the same step and agents, sampled events (a located run integrates alone), and few
/// agents (a large run's kinds are lanes already).
pub(crate) fn batchable(a: &Scenario, b: &Scenario) -> bool {
    small(a)
        && small(b)
        && a.m == b.m
        && a.dt.to_bits() == b.dt.to_bits()
        && a.graph.len() == b.graph.len()
}

/// Runs with more agents than this are not batched.
const BATCH_AGENTS: usize = 64;

/// Whether `sc` can join a batch at all: few agents and sampled events.
pub(crate) fn small(sc: &Scenario) -> bool {
    sc.graph.len() < BATCH_AGENTS && sc.events == Events::Sampled
}

/// Runs `scenarios` (of one model, pairwise [`batchable`]) stepped together, sequentially
/// on this thread; each result as [`super::run_with`] gives it on one thread, in order. A
/// run leaves the batch when it ends or fails; setting `stop` ends every run within one
/// step with [`SimError::Interrupted`](crate::sim::SimError::Interrupted).
pub(crate) fn run_batch(scenarios: &[&Scenario], stop: &AtomicBool) -> Vec<ColumnsResult> {
    let Some(first) = scenarios.first() else {
        return Vec::new();
    };
    let (model, m, dt) = (&*first.model, first.m, first.dt);
    let agents = first.graph.len() + 1;
    let mut ended: Vec<(usize, ColumnsResult)> = Vec::with_capacity(scenarios.len());
    let mut live: Vec<(usize, Runner<'_>)> = Vec::with_capacity(scenarios.len());
    for (i, sc) in scenarios.iter().enumerate() {
        debug_assert!(batchable(first, sc), "run {i} cannot join the batch");
        if let Some(refusal) = log_refusal(sc) {
            ended.push((i, Err(refusal)));
            continue;
        }
        match Runner::new(sc, false, stop) {
            Some(mut r) => {
                r.init();
                live.push((i, r));
            }
            None => ended.push((i, Err(stopped_at_start(sc)))),
        }
    }
    let mut cache_mid = vec![0.0; model.cache_len()];
    let mut cache_end = vec![0.0; model.cache_len()];
    let mut joint: Option<Joint> = None;
    let mut shared = SharedThresholds::of(scenarios);
    let mut k = 0;
    while !live.is_empty() {
        if live.iter().any(|(_, r)| r.sc.steps == k) {
            let (done, rest): (Vec<_>, Vec<_>) =
                live.into_iter().partition(|(_, r)| r.sc.steps == k);
            ended.extend(done.into_iter().map(|(i, r)| (i, Ok(r.finish(k)))));
            (live, joint) = (rest, None);
            continue;
        }
        if stop.load(Ordering::Relaxed) {
            let t = k as f64 * dt;
            ended.extend(live.drain(..).map(|(i, r)| (i, Err(r.interrupted(t, k)))));
            break;
        }
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        model.prepare_two([t0 + 0.5 * dt, t1], &mut cache_mid, &mut cache_end);
        let caches = StageCaches {
            mid: &cache_mid,
            end: &cache_end,
        };
        let j = joint.get_or_insert_with(|| Joint::new(model, m, agents, &live));
        j.gather(&live);
        let chunk = Stepped {
            x: &mut j.x,
            rates: Rates {
                m,
                f: &mut j.f,
                dtick: &mut j.dtick,
                xdot: &mut j.xdot,
            },
        };
        let (times, w) = ((t0, t1), &mut j.work);
        let bad = if m == 1 {
            kernels::step_in::<1>(w, model, dt, times, &caches, &j.plan, &j.u, chunk)
        } else {
            kernels::step_in::<DYNAMIC_M>(w, model, dt, times, &caches, &j.plan, &j.u, chunk)
        };
        j.share_leader(agents * m, m);
        if bad.is_some() {
            // Each run's report, as alone: found before the scatter, while each run's own
            // buffers still hold the start of the step.
            let failed: Vec<Option<Bad>> = live
                .iter()
                .enumerate()
                .map(|(jr, (_, r))| {
                    let na = r.x.len();
                    r.blame(&j.x[jr * na..(jr + 1) * na], (t0, t1), &caches)
                })
                .collect();
            j.scatter(&mut live);
            let mut rest = Vec::with_capacity(live.len());
            for ((i, r), bad) in live.into_iter().zip(failed) {
                match bad {
                    Some(bad) => ended.push((i, Err(r.diverged(&bad, k)))),
                    None => rest.push((i, r)),
                }
            }
            (live, joint) = (rest, None);
        } else {
            j.scatter(&mut live);
        }
        let t = (k + 1) as f64 * dt;
        shared.at(t);
        for (i, r) in &mut live {
            if shared.shares[*i] {
                copy(&mut r.thresholds, &shared.thresholds);
                r.tick_at(k + 1, t, false);
            } else {
                r.tick(k + 1, false);
            }
        }
        k += 1;
    }
    ended.sort_by_key(|e| e.0);
    ended.into_iter().map(|e| e.1).collect()
}

impl Runner<'_> {
    /// The report of this run if its stepped states `x1` (the step from `t0` to `t1`, its
    /// own buffers still at `t0`) are not all finite: the first agent in agent order whose
    /// own expressions fail from finite inputs ([`own_fault`]), else the first non-finite
    /// state.
    fn blame(&self, x1: &[f64], times: (f64, f64), caches: &StageCaches<'_>) -> Option<Bad> {
        let m = self.m;
        let model = &*self.sc.model;
        let mut found: Option<Bad> = None;
        for (a, xa) in x1.chunks(m).enumerate() {
            let Some(&value) = xa.iter().find(|v| !v.is_finite()) else {
                continue;
            };
            let r = a * m..(a + 1) * m;
            let start = Start {
                x0: &self.x[r.clone()],
                f0: &self.f[r.clone()],
                d0: model.is_disturbed(a).then(|| &self.dtick[r]),
                u: (a > 0).then(|| &self.u[(a - 1) * m..a * m]),
            };
            let pair = (caches.mid, caches.end);
            let fault = own_fault(model, a, self.sc.dt, times, pair, start);
            found = Some(Bad::first(
                found,
                Bad {
                    slot: a,
                    value,
                    fault,
                },
            ));
        }
        found
    }
}
