//! The `local` law's pass over a chunk of followers (README, "Where we deviate from the
//! paper, and why"): errors and statistics, the same [`local_tick`] as the
//! microcontroller agent on views into the harness's buffers, and the events.

use super::chunks::{Cut, cut};
use super::kernels::{Published, Scratch, dim, error_sample, log_event};
use super::record::EventLog;
use super::scenario::Scenario;
use super::stats::FollowerStats;
use crate::local::{LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, local_tick};
use crate::real::copy_short as copy;
use crate::trigger::TriggerState;

/// Read-only inputs of the local-law pass.
pub(crate) struct LocalView<'a> {
    pub sc: &'a Scenario,
    pub k: usize,
    pub t: f64,
    pub init: bool,
    pub x: &'a [f64],
    pub xdot: &'a [f64],
    pub f: &'a [f64],
    /// The broadcasts of the previous ticks (layout of [`Published`]).
    pub published: &'a [f64],
    /// The time-only threshold of each distinct trigger at `t`.
    pub thresholds: &'a [f64],
    /// Write each follower's `e` and `sigma` into the chunk's buffers (only the
    /// trajectory reads them under `local`; otherwise they stay untouched).
    pub keep: bool,
}

/// Per-follower state the local-law pass updates (chunk slices of followers `i0..`).
pub(crate) struct LocalChunk<'a> {
    /// State dimension.
    pub m: usize,
    pub triggers: &'a mut [TriggerState<f64>],
    pub u: &'a mut [f64],
    pub s_ref: &'a mut [f64],
    pub sigma: &'a mut [f64],
    pub e: &'a mut [f64],
    pub stats: &'a mut [FollowerStats],
    /// The broadcasts after this tick (layout of [`Published`]): new where fired, the
    /// published ones otherwise.
    pub next: &'a mut [f64],
}

impl Cut for LocalChunk<'_> {
    fn len(&self) -> usize {
        self.triggers.len()
    }

    fn split_off(&mut self, n: usize) -> Self {
        let (n, m) = (n.min(self.len()), self.m);
        LocalChunk {
            m,
            triggers: cut(&mut self.triggers, n),
            u: cut(&mut self.u, n * m),
            s_ref: cut(&mut self.s_ref, n * m),
            sigma: cut(&mut self.sigma, n * m),
            e: cut(&mut self.e, n * m),
            stats: cut(&mut self.stats, n),
            next: cut(&mut self.next, 2 * n * m),
        }
    }
}

/// One tick of the `local` law for followers `i0..`: errors and statistics, the same
/// [`local_tick`] as the microcontroller agent on views into the harness's buffers, and
/// the events (into `log` when given).
/// `M`: see [`dim`].
pub(crate) fn local_pass<const M: usize>(
    v: &LocalView<'_>,
    i0: usize,
    c: LocalChunk<'_>,
    mut log: Option<&mut EventLog>,
) {
    let sc = v.sc;
    let m = dim::<M>(sc.m);
    let n = c.triggers.len();
    let (x0, v0) = (&v.x[..m], &v.f[..m]);
    // The chunk's own rows of every buffer, cut once to their exact lengths, so that the
    // loop below indexes within them without a bounds check of its own.
    let own = (i0 + 1) * m..(i0 + 1 + n) * m;
    let (xs, xdots, fs) = (&v.x[own.clone()], &v.xdot[own.clone()], &v.f[own]);
    let alphas = &sc.offsets[i0 * m..(i0 + n) * m];
    let graph = sc.graph();
    let (degrees, pins) = (&graph.in_degree()[i0..i0 + n], &graph.pinning()[i0..i0 + n]);
    let kinds = &sc.trigger_of()[i0..i0 + n];
    let mine = &v.published[2 * m * i0..2 * m * (i0 + n)];
    let LocalChunk {
        triggers,
        u,
        s_ref,
        sigma,
        e,
        stats,
        next,
        ..
    } = c;
    let (u, s_ref, sigma, e) = (
        &mut u[..n * m],
        &mut s_ref[..n * m],
        &mut sigma[..n * m],
        &mut e[..n * m],
    );
    let (stats, next) = (&mut stats[..n], &mut next[..2 * n * m]);
    let mut scratch = Scratch::new(7 * m);
    let buf = scratch.get(7 * m);
    let (el, rest) = buf.split_at_mut(m);
    let (sg, rest) = rest.split_at_mut(m);
    let (sgd, rest) = rest.split_at_mut(m);
    let (s, rest) = rest.split_at_mut(m);
    let (sd, rest) = rest.split_at_mut(m);
    let (rv, rx) = rest.split_at_mut(m);
    for li in 0..n {
        let i = i0 + li;
        let r = li * m..(li + 1) * m;
        let e = if v.keep { &mut e[r.clone()] } else { &mut *el };
        let (x, xdot, alpha) = (&xs[r.clone()], &xdots[r.clone()], &alphas[r.clone()]);
        let st = &mut stats[li];
        error_sample(sc, v.k, v.init, (x, x0, alpha), &u[r.clone()], e, st);
        let kind = kinds[li] as usize;
        let params = &sc.trigger_kinds()[kind];
        let law = LocalLaw::unchecked(sc.reaching, degrees[li], pins[li], params.signal());
        let leader = (law.pin() > 0.0).then_some(LeaderView { x0, v0 });
        let f_i = &fs[r.clone()];
        let b = 2 * m * li..2 * m * (li + 1);
        copy(&mut next[b.clone()], &mine[b.clone()]);
        let (bx, bv) = next[b].split_at_mut(m);
        let d = local_tick(
            &law,
            (params, &mut triggers[li]),
            LocalMemory {
                u: &mut u[r.clone()],
                s_ref: &mut s_ref[r.clone()],
                bx,
                bv,
            },
            LocalScratch {
                sigma: sg,
                sigma_dot: sgd,
                s,
                s_dot: sd,
                ref_v: rv,
                ref_x: rx,
            },
            &Published::<M> {
                sc,
                i,
                b: v.published,
            },
            LocalInput {
                t: v.t,
                x,
                xdot,
                alpha,
                leader,
                init: v.init,
                time_threshold: Some(v.thresholds[kind]),
            },
            |_, _, out| copy(out, f_i),
        );
        if v.keep {
            copy(&mut sigma[r.clone()], sg);
        }
        log_event(i, (v.t, v.k), &d, st, &u[r], log.as_deref_mut());
    }
}
