//! The `local` law's pass over a chunk of followers (README, "Where we deviate from the
//! paper, and why"): errors and statistics, the same [`local_tick`] as the
//! microcontroller agent on views into the harness's buffers, and the events.

use std::vec::Vec;

use super::chunks::{Cut, cut};
use super::event_columns::EventSink;
use super::kernels::{Scratch, Summed, dim, error_sample, log_event, neighbour_sums};
use super::scenario::Scenario;
use super::stats::FollowerStats;
use crate::fixed_rule::WithParams;
use crate::local::{LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, local_tick};
use crate::real::copy_short as copy;
use crate::rule::TriggerParams;
use crate::trigger::TriggerState;

// The tick of blocks of one-dimensional followers that share one trigger, beside this
// file.
#[path = "local_block.rs"]
mod local_block;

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
/// `M`: see [`dim`]. When all the followers share one trigger (the rule and its options),
/// the pass is compiled once per rule and runs the copy of this one
/// ([`TriggerParams::fixed`]): the trigger's matches on the rule fold away, and its
/// parameters and time-only threshold are read once per chunk, not per follower.
pub(crate) fn local_pass<const M: usize, S: EventSink>(
    v: &LocalView<'_>,
    i0: usize,
    c: LocalChunk<'_>,
    log: Option<&mut S>,
) {
    super::wide::wide(
        #[inline(always)]
        || match v.sc.trigger_kinds() {
            [params] => params.fixed(Pass::<M, S> { v, i0, c, log }),
            kinds => followers::<M, _, S>(
                v,
                i0,
                c,
                log,
                &PerKind {
                    kinds,
                    thresholds: v.thresholds,
                },
            ),
        },
    )
}

/// Where the pass finds a follower's trigger parameters and their time-only threshold
/// (the centralized laws' pass in `central.rs` too).
pub(super) trait ChunkTriggers {
    /// Those of trigger kind `kind` ([`Scenario::trigger_of`]).
    fn of(&self, kind: usize) -> (&TriggerParams<f64>, f64);
}

/// Followers of several trigger kinds: looked up per follower.
pub(super) struct PerKind<'a> {
    pub kinds: &'a [TriggerParams<f64>],
    pub thresholds: &'a [f64],
}

impl ChunkTriggers for PerKind<'_> {
    #[inline(always)]
    fn of(&self, kind: usize) -> (&TriggerParams<f64>, f64) {
        (&self.kinds[kind], self.thresholds[kind])
    }
}

/// Followers that all share one trigger.
pub(super) struct Shared {
    pub params: TriggerParams<f64>,
    pub threshold: f64,
}

impl ChunkTriggers for Shared {
    #[inline(always)]
    fn of(&self, _: usize) -> (&TriggerParams<f64>, f64) {
        (&self.params, self.threshold)
    }
}

/// [`local_pass`]'s arguments, waiting for the shared trigger with its rule fixed.
struct Pass<'v, 'a, 'l, const M: usize, S> {
    v: &'v LocalView<'a>,
    i0: usize,
    c: LocalChunk<'a>,
    log: Option<&'l mut S>,
}

impl<const M: usize, S: EventSink> WithParams<f64> for Pass<'_, '_, '_, M, S> {
    type Out = ();

    #[inline(always)]
    fn with(self, params: TriggerParams<f64>) {
        let (v, i0, threshold) = (self.v, self.i0, self.v.thresholds[0]);
        if M == 1 && local_block::takes(v.sc.m, &params, v.init, v.sc.reaching.is_root()) {
            let n = self.c.len();
            let mut sums = SUMS.take();
            neighbour_sums::<M>(&v.sc.graph, 1, i0..i0 + n, v.published, &mut sums);
            local_block::block_pass(v, i0, self.c, self.log, (&params, threshold), &sums);
            SUMS.set(sums);
            return;
        }
        let shared = Shared { params, threshold };
        followers::<M, _, S>(v, i0, self.c, self.log, &shared);
    }
}

/// [`local_pass`] with the trigger parameters from `triggers`.
#[inline(always)]
fn followers<const M: usize, P: ChunkTriggers, S: EventSink>(
    v: &LocalView<'_>,
    i0: usize,
    c: LocalChunk<'_>,
    mut log: Option<&mut S>,
    triggers_of: &P,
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
    let stats = &mut stats[..n];
    // Each follower's broadcast after this tick, beside the one it published.
    let broadcasts = next[..2 * n * m]
        .chunks_exact_mut(2 * m)
        .zip(mine.chunks_exact(2 * m));
    let mut scratch = Scratch::new(7 * m);
    let buf = scratch.get(7 * m);
    let (el, rest) = buf.split_at_mut(m);
    let (sg, rest) = rest.split_at_mut(m);
    let (sgd, rest) = rest.split_at_mut(m);
    let (s, rest) = rest.split_at_mut(m);
    let (sd, rest) = rest.split_at_mut(m);
    let (rv, rx) = rest.split_at_mut(m);
    // The chunk's neighbour sums, summed before the loop (follower li's `ref_x` at
    // `2 m li..`, its `ref_v` after it), in a buffer this thread reuses.
    let mut sums = SUMS.take();
    neighbour_sums::<M>(&sc.graph, sc.m, i0..i0 + n, v.published, &mut sums);
    for (li, (next, mine)) in broadcasts.enumerate() {
        let i = i0 + li;
        let r = li * m..(li + 1) * m;
        let e = if v.keep { &mut e[r.clone()] } else { &mut *el };
        let (x, xdot, alpha) = (&xs[r.clone()], &xdots[r.clone()], &alphas[r.clone()]);
        let st = &mut stats[li];
        error_sample(sc, v.k, v.init, (x, x0, alpha), &u[r.clone()], e, st);
        let (params, threshold) = triggers_of.of(kinds[li] as usize);
        let law = LocalLaw::unchecked(sc.reaching, degrees[li], pins[li], params.signal());
        let leader = (law.pin() > 0.0).then_some(LeaderView { x0, v0 });
        let f_i = &fs[r.clone()];
        copy(next, mine);
        let (bx, bv) = next.split_at_mut(m);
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
            &Summed {
                x: &sums[2 * m * li..2 * m * li + m],
                v: &sums[2 * m * li + m..2 * m * (li + 1)],
            },
            LocalInput {
                t: v.t,
                x,
                xdot,
                alpha,
                leader,
                init: v.init,
                time_threshold: Some(threshold),
            },
            |_, _, out| copy(out, f_i),
        );
        if v.keep {
            copy(&mut sigma[r.clone()], sg);
        }
        log_event(i, (v.t, v.k), &d, st, &u[r], log.as_deref_mut());
    }
    SUMS.set(sums);
}

std::thread_local! {
    /// The neighbour sums of [`followers`] on this thread.
    static SUMS: core::cell::Cell<Vec<f64>> = const { core::cell::Cell::new(Vec::new()) };
}
