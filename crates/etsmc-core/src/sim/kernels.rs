//! Per-agent kernels of the harness. Each works on a contiguous range of agents with
//! disjoint output slices, so the harness can run ranges one after another or in
//! parallel and get the same numbers either way (no value depends on another agent of
//! the same pass).

use std::vec;
use std::vec::Vec;

use super::blame::{Bad, Start, own_fault};
use super::chunks::{Rates, Stepped};
use super::event_columns::{EventColumns, EventSink};
use super::graph::Graph;
use super::model::Model;
use super::scenario::Scenario;
use super::stats::FollowerStats;
use crate::expr::Packed;
use crate::local::Neighbourhood;
use crate::real::{copy_short as copy, norm};
use crate::trigger::Decision;

/// Values a [`Scratch`] holds on the stack (the local pass's six vectors for m <= 13, the
/// step's ten per agent for a chunk of up to 8 values); larger areas use a heap buffer
/// per call.
const STACK_LEN: usize = 80;

/// A small per-call scratch area of `len` values, zeroed: on the stack when it fits.
pub(crate) struct Scratch {
    stack: [f64; STACK_LEN],
    heap: Vec<f64>,
}

impl Scratch {
    pub(crate) fn new(len: usize) -> Self {
        Self {
            stack: [0.0; STACK_LEN],
            heap: if len > STACK_LEN {
                vec![0.0; len]
            } else {
                Vec::new()
            },
        }
    }

    pub(crate) fn get(&mut self, len: usize) -> &mut [f64] {
        if len <= self.stack.len() {
            &mut self.stack[..len]
        } else {
            &mut self.heap[..len]
        }
    }
}

/// The `M` of a kernel compiled for any state dimension: it reads the scenario's `m` at
/// run time (see [`dim`]).
pub(crate) const DYNAMIC_M: usize = 0;

/// The state dimension of a kernel compiled for `M`: `M` when the caller knows it at
/// compile time (the harness uses `M = 1`, so that per-component loops and slice
/// lengths are constants), or the scenario's `m` for [`DYNAMIC_M`]. The numbers are the
/// same either way.
#[inline(always)]
pub(crate) fn dim<const M: usize>(m: usize) -> usize {
    debug_assert!(
        M == DYNAMIC_M || M == m,
        "kernel compiled for m = {M} run with m = {m}"
    );
    if M == DYNAMIC_M { m } else { M }
}

/// Per-stage caches of the model (time-only values) for one step.
pub(crate) struct StageCaches<'a> {
    pub mid: &'a [f64],
    pub end: &'a [f64],
}

/// Adds disturbance and held control: `out = drift + d + u` (`d = 0` for `None`: the
/// same additions, without reading a buffer of zeros).
#[inline]
fn true_rate(drift: &[f64], d: Option<&[f64]>, u: Option<&[f64]>, out: &mut [f64]) {
    for c in 0..out.len() {
        out[c] = drift[c] + d.map_or(0.0, |d| d[c]) + u.map_or(0.0, |u| u[c]);
    }
}

/// Evaluates agents `a0..` at the grid time `t` into `out`: nominal drift into `f`,
/// disturbance into `dtick` (disturbed agents only: the others' entries are never written
/// or read, and stay 0), true rate under the held control into `xdot`. `x` and `u` are
/// the whole run's.
pub(crate) fn eval_tick(
    sc: &Scenario,
    t: f64,
    cache: &[f64],
    a0: usize,
    x: &[f64],
    u: &[f64],
    out: Rates<'_>,
) {
    let m = sc.m;
    let model = &*sc.model;
    let Rates { f, dtick, xdot, .. } = out;
    for (la, a) in (a0..a0 + f.len() / m).enumerate() {
        let r = la * m..(la + 1) * m;
        model.drift(a, t, &x[a * m..(a + 1) * m], cache, &mut f[r.clone()]);
        let disturbed = model.is_disturbed(a);
        if disturbed {
            model.disturbance(a, t, cache, &mut dtick[r.clone()]);
        }
        let ua = (a > 0).then(|| &u[(a - 1) * m..a * m]);
        let d = disturbed.then(|| &dtick[r.clone()]);
        true_rate(&f[r.clone()], d, ua, &mut xdot[r]);
    }
}

/// Kinds with fewer agents than this in a chunk are evaluated agent by agent (all of them
/// in one [`Model::drift_each`] call) rather than as lanes of one program.
const LANES_MIN: usize = 4;

/// An entry of [`Plan::controls`] for an agent without a control (the leader).
const NO_CONTROL: u32 = u32::MAX;

/// The order in which one chunk's agents are evaluated: first the agents of kinds with few
/// agents in the chunk (one [`Model::drift_each`] call), then the other kinds (one
/// [`Model::drift_lanes`] call each), grouped by [`Model::kind`] (stable, so in chunk
/// order within a kind).
///
/// A chunk is a range of one run's agents ([`Plan::new`]) or the agents of several runs
/// of one model side by side ([`Plan::runs`]): each entry says which of the model's agents
/// it is, where its values are in the chunk's buffers and where its held control is.
pub(crate) struct Plan {
    /// The model's agent index of each entry, in evaluation order.
    agents: Vec<u32>,
    /// The entry's position in the chunk's buffers (`x`, rates: `slot m..(slot + 1) m`).
    slots: Vec<u32>,
    /// The entry's held control in `u` (`u[c m..(c + 1) m]`), [`NO_CONTROL`] for a leader.
    controls: Vec<u32>,
    /// [`Model::is_disturbed`] of each of `agents`.
    disturbed: Vec<bool>,
    /// `agents[..each]` are evaluated one by one, or by this program of the model's.
    each: u32,
    packed: Option<Packed>,
    /// End (exclusive) of each lane group in `agents`, after `each`.
    ends: Vec<u32>,
}

impl Plan {
    /// The plan for agents `a0..a0 + len` of one run, whose held controls are the run's
    /// (follower `i`'s at `u[(i - 1) m..]`).
    pub(crate) fn new(model: &dyn Model, a0: usize, len: usize) -> Plan {
        let entries = (a0..a0 + len).map(|a| {
            let control = if a == 0 { NO_CONTROL } else { a as u32 - 1 };
            (a as u32, (a - a0) as u32, control)
        });
        Plan::of(model, entries)
    }

    /// The plan for `runs` runs of one model of `agents` agents (leader included) side by
    /// side: run `j`'s agents at slots `j agents..`, its held controls at `u[j (agents - 1)
    /// m..]`. Agents of one kind in all the runs are lanes of one program. With
    /// `one_leader`, the first run's leader stands for every run's (the runs' leaders are
    /// the same: the caller copies its values to the other runs' slots).
    pub(crate) fn runs(model: &dyn Model, agents: usize, runs: usize, one_leader: bool) -> Plan {
        let entries = (0..runs).flat_map(move |j| {
            let first = usize::from(one_leader && j > 0);
            (first..agents).map(move |a| {
                let control = if a == 0 {
                    NO_CONTROL
                } else {
                    (j * (agents - 1) + a - 1) as u32
                };
                (a as u32, (j * agents + a) as u32, control)
            })
        });
        Plan::of(model, entries)
    }

    /// The plan of `(agent, slot, control)` entries given in chunk order.
    fn of(model: &dyn Model, entries: impl Iterator<Item = (u32, u32, u32)>) -> Plan {
        let mut sorted: Vec<(u32, u32, u32)> = entries.collect();
        let kind = |e: &(u32, u32, u32)| model.kind(e.0 as usize);
        sorted.sort_by_key(kind);
        let groups: Vec<&[(u32, u32, u32)]> = sorted.chunk_by(|a, b| kind(a) == kind(b)).collect();
        let (small, large): (Vec<_>, Vec<_>) =
            groups.into_iter().partition(|g| g.len() < LANES_MIN);
        let mut order: Vec<(u32, u32, u32)> = small.concat();
        let each = order.len() as u32;
        let mut ends = Vec::with_capacity(large.len());
        for g in large {
            order.extend_from_slice(g);
            ends.push(order.len() as u32);
        }
        let agents: Vec<u32> = order.iter().map(|e| e.0).collect();
        Plan {
            slots: order.iter().map(|e| e.1).collect(),
            controls: order.iter().map(|e| e.2).collect(),
            disturbed: order
                .iter()
                .map(|e| model.is_disturbed(e.0 as usize))
                .collect(),
            packed: (each > 0)
                .then(|| model.pack(&agents[..each as usize]))
                .flatten(),
            agents,
            each,
            ends,
        }
    }

    /// Drifts of all the plan's agents at `t`, states and results in plan order.
    fn drifts(
        &self,
        model: &dyn Model,
        m: usize,
        t: f64,
        x: &[f64],
        cache: &[f64],
        out: &mut [f64],
    ) {
        let mut s = self.each as usize;
        match &self.packed {
            Some(p) => p.run(t, &x[..s * m], cache, &mut out[..s * m]),
            None if s > 0 => {
                model.drift_each(&self.agents[..s], t, &x[..s * m], cache, &mut out[..s * m]);
            }
            None => {}
        }
        for &e in &self.ends {
            let e = e as usize;
            model.drift_lanes(
                &self.agents[s..e],
                t,
                &x[s * m..e * m],
                cache,
                &mut out[s * m..e * m],
            );
            s = e;
        }
    }
}

/// One RK4 step from `t0 = k dt` to `t1 = (k + 1) dt` for the agents of `chunk` (each
/// agent's right-hand side depends only on its own state, the time and its held control),
/// then the tick evaluation at the new time. The rates of `chunk` hold the values at `t0`
/// on entry and at `t1` on return; `u` holds the controls `plan` points to. The agents are
/// visited stage by stage in `plan` order, each with the same operations as alone.
/// Returns the chunk's non-finite state reported first ([`Bad::key`]: an agent whose own
/// expressions fail from finite inputs, else the lowest slot), if any.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step<const M: usize>(
    model: &dyn Model,
    dt: f64,
    times: (f64, f64),
    caches: &StageCaches<'_>,
    plan: &Plan,
    u: &[f64],
    chunk: Stepped<'_>,
) -> Option<Bad> {
    let len = 10 * chunk.x.len();
    // One work area per thread, reused by every chunk it steps (zeroing a fresh one per
    // chunk cost more than the writes `step_in` needs).
    STEP_WORK.with_borrow_mut(|work| {
        if work.len() < len {
            work.resize(len, 0.0);
        }
        let work = &mut work[..len];
        super::wide::wide(
            #[inline(always)]
            || step_in::<M>(work, model, dt, times, caches, plan, u, chunk),
        )
    })
}

std::thread_local! {
    /// The work area of [`step`] on this thread.
    static STEP_WORK: core::cell::RefCell<Vec<f64>> = const { core::cell::RefCell::new(Vec::new()) };
}

/// [`step`] in the work area `work` (10 values per state value of the chunk), whatever
/// it holds: every value is written before it is read (the disturbances of undisturbed
/// agents and the leader's control as 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn step_in<const M: usize>(
    work: &mut [f64],
    model: &dyn Model,
    dt: f64,
    (t0, t1): (f64, f64),
    caches: &StageCaches<'_>,
    plan: &Plan,
    u: &[f64],
    chunk: Stepped<'_>,
) -> Option<Bad> {
    let Stepped {
        x,
        rates: Rates {
            m, f, dtick, xdot, ..
        },
    } = chunk;
    let m = dim::<M>(m);
    let h2 = 0.5 * dt;
    let len = x.len();
    let (xs, rest) = work.split_at_mut(len);
    let (us, rest) = rest.split_at_mut(len);
    let (k1, rest) = rest.split_at_mut(len);
    let (k2, rest) = rest.split_at_mut(len);
    let (k3, rest) = rest.split_at_mut(len);
    let (k4, rest) = rest.split_at_mut(len);
    let (st, rest) = rest.split_at_mut(len);
    let (dmid, rest) = rest.split_at_mut(len);
    let (dend, fs) = rest.split_at_mut(len);
    let entries = || {
        plan.agents
            .iter()
            .zip(&plan.slots)
            .zip(&plan.controls)
            .zip(&plan.disturbed)
    };
    // The plan-order rows (agent `p`'s at `p m..(p + 1) m`) as iterators beside the
    // entries, so that only the slot's and the control's rows are bounds-checked.
    let gather = xs
        .chunks_exact_mut(m)
        .zip(us.chunks_exact_mut(m))
        .zip(k1.chunks_exact_mut(m))
        .zip(dmid.chunks_exact_mut(m).zip(dend.chunks_exact_mut(m)));
    for ((((xs, us), k1), (dmid, dend)), (((&a, &slot), &control), &disturbed)) in
        gather.zip(entries())
    {
        let q = slot as usize * m..(slot as usize + 1) * m;
        copy(xs, &x[q.clone()]);
        if control != NO_CONTROL {
            let c = control as usize;
            copy(us, &u[c * m..(c + 1) * m]);
        } else {
            us.fill(0.0);
        }
        true_rate(&f[q.clone()], disturbed.then(|| &dtick[q]), Some(&*us), k1);
        if disturbed {
            model.disturbance(a as usize, t0 + h2, caches.mid, dmid);
            model.disturbance(a as usize, t1, caches.end, dend);
        } else {
            dmid.fill(0.0);
            dend.fill(0.0);
        }
    }
    for q in 0..len {
        st[q] = xs[q] + h2 * k1[q];
    }
    plan.drifts(model, m, t0 + h2, st, caches.mid, k2);
    for q in 0..len {
        k2[q] += dmid[q] + us[q];
        st[q] = xs[q] + h2 * k2[q];
    }
    plan.drifts(model, m, t0 + h2, st, caches.mid, k3);
    for q in 0..len {
        k3[q] += dmid[q] + us[q];
        st[q] = xs[q] + dt * k3[q];
    }
    plan.drifts(model, m, t1, st, caches.end, k4);
    let w = dt / 6.0;
    for q in 0..len {
        k4[q] += dend[q] + us[q];
        xs[q] += w * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]);
    }
    plan.drifts(model, m, t1, xs, caches.end, fs);
    let mut bad: Option<Bad> = None;
    let scatter = xs
        .chunks_exact(m)
        .zip(us.chunks_exact(m))
        .zip(fs.chunks_exact(m).zip(dend.chunks_exact(m)));
    for (((xs, us), (fs, dend)), (((&a, &slot), &control), &disturbed)) in scatter.zip(entries()) {
        let slot = slot as usize;
        let q = slot * m..(slot + 1) * m;
        if let Some(&value) = xs.iter().find(|v| !v.is_finite()) {
            // Off the hot path: `x`, `f`, `dtick` still hold this agent's start of step.
            let start = Start {
                x0: &x[q.clone()],
                f0: &f[q.clone()],
                d0: disturbed.then(|| &dtick[q.clone()]),
                u: (control != NO_CONTROL).then_some(us),
            };
            let pair = (caches.mid, caches.end);
            let fault = own_fault(model, a as usize, dt, (t0, t1), pair, start);
            bad = Some(Bad::first(bad, Bad { slot, value, fault }));
        }
        copy(&mut x[q.clone()], xs);
        copy(&mut f[q.clone()], fs);
        if disturbed {
            copy(&mut dtick[q.clone()], dend);
        }
        true_rate(fs, Some(dend), Some(us), &mut xdot[q]);
    }
    bad
}

/// The tracking error `e = x_i - x_0 - alpha_i` of one follower (`x_i`, `x_0`, `alpha_i`
/// its own slices) and its running statistics, under the control `held`.
#[inline(always)]
pub(crate) fn error_sample(
    sc: &Scenario,
    k: usize,
    init: bool,
    (xi, x0, alpha): (&[f64], &[f64], &[f64]),
    held: &[f64],
    e: &mut [f64],
    st: &mut FollowerStats,
) {
    for c in 0..e.len() {
        e[c] = xi[c] - x0[c] - alpha[c];
    }
    if !init {
        st.effort += norm(held) * sc.dt;
    }
    st.observe(k, norm(e), 2 * k >= sc.steps, sc.settle_tol);
}

/// Counts the events of followers `i0..` at `t = step * dt` (the fired `decisions`) in
/// their statistics and, when `log` is given, appends them in agent order (`u`: the
/// chunk's controls after the update).
pub(crate) fn log_events(
    m: usize,
    i0: usize,
    (t, step): (f64, usize),
    decisions: &[Decision<f64>],
    stats: &mut [FollowerStats],
    u: &[f64],
    mut log: Option<&mut EventColumns>,
) {
    for (li, d) in decisions.iter().enumerate().filter(|(_, d)| d.fired) {
        let u = &u[li * m..(li + 1) * m];
        log_event(i0 + li, (t, step), d, &mut stats[li], u, log.as_deref_mut());
    }
}

/// [`log_events`] for one follower `i` (0-based) and its control `u`.
#[inline(always)]
pub(crate) fn log_event(
    i: usize,
    (t, step): (f64, usize),
    d: &Decision<f64>,
    st: &mut FollowerStats,
    u: &[f64],
    log: Option<&mut impl EventSink>,
) {
    if !d.fired {
        return;
    }
    let (k, iet, iet_steps) = st.event(t, step as u64);
    if let Some(ev) = log {
        // The casts keep every value: a run that keeps its log has at most
        // `LOG_STEPS_MAX` steps (`check_log_steps`), so at most that many events of one
        // follower on the grid; a located run's `k` saturates, and the run stops with an
        // error at its next step or at its end (`check_log_counts`).
        let k = k.min(u64::from(u32::MAX)) as u32;
        let idx = (k, step as u32, iet_steps as u32);
        let (signal, g) = (d.signal, d.g);
        ev.push(
            (i + 1) as u32,
            idx,
            (t, iet),
            d.reason.code(),
            (signal, g),
            u,
        );
    }
}

/// In-neighbour broadcasts of one follower, read from the published table (follower `j`'s
/// broadcast state and rate are `b[2 m j..2 m j + m]` and `b[2 m j + m..2 m (j + 1)]`, side
/// by side so that one neighbour is one memory access).
pub(crate) struct Published<'a, const M: usize> {
    /// State dimension.
    pub m: usize,
    /// The follower's in-neighbours (0-based), its row of [`Graph::cols`](super::Graph::cols).
    pub cols: &'a [usize],
    /// Their weights `a_ij`, the same row of [`Graph::weights`](super::Graph::weights).
    pub weights: &'a [f64],
    pub b: &'a [f64],
}

impl<'a, const M: usize> Published<'a, M> {
    /// Follower `i`'s (0-based) in-neighbours in `sc`'s graph, reading the table `b`.
    pub(crate) fn of(sc: &'a Scenario, i: usize, b: &'a [f64]) -> Self {
        let r = sc.graph.row(i);
        Published {
            m: sc.m,
            cols: &sc.graph.cols()[r.clone()],
            weights: &sc.graph.weights()[r],
            b,
        }
    }
}

impl<const M: usize> Neighbourhood<f64> for Published<'_, M> {
    #[inline(always)] // the local pass is compiled per rule (sim/local_pass.rs)
    fn for_each_neighbour(&self, mut f: impl FnMut(f64, &[f64], &[f64])) {
        let m = dim::<M>(self.m);
        if M == 1 {
            // The table as pairs: one bounds check per neighbour, on `j` itself.
            let (pairs, _) = self.b.as_chunks::<2>();
            for (&j, &a) in self.cols.iter().zip(self.weights) {
                let (bx, bv) = pairs[j].split_at(1);
                f(a, bx, bv);
            }
            return;
        }
        for (&j, &a) in self.cols.iter().zip(self.weights) {
            let (bx, bv) = self.b[2 * m * j..2 * m * (j + 1)].split_at(m);
            f(a, bx, bv);
        }
    }
}

/// One follower's neighbour sums, summed beforehand by [`neighbour_sums`]: `ref_x` and
/// `ref_v` of [`Neighbourhood::weighted_sums`]. The same neighbours, weights and order as
/// [`Published`] of the follower, so the same sums to the last bit.
pub(crate) struct Summed<'a> {
    /// `sum_j a_ij x_hat_j`.
    pub x: &'a [f64],
    /// `sum_j a_ij v_hat_j`.
    pub v: &'a [f64],
}

impl Neighbourhood<f64> for Summed<'_> {
    /// One neighbour of weight 1 whose broadcast is the sums (`0 + 1 s = s`: a sum from
    /// zero is never `-0`).
    #[inline(always)]
    fn for_each_neighbour(&self, mut f: impl FnMut(f64, &[f64], &[f64])) {
        f(1.0, self.x, self.v);
    }

    #[inline(always)]
    fn weighted_sums(&self, ref_x: &mut [f64], ref_v: &mut [f64]) {
        copy(ref_x, self.x);
        copy(ref_v, self.v);
    }
}

/// The neighbour sums of the followers `range` (0-based) of `graph`, state dimension
/// `m`, into `out` (the `li`-th one's `ref_x` at `2 m li..2 m li + m`, its `ref_v` after
/// it): the same values, to the last bit, as each follower's
/// [`Neighbourhood::weighted_sums`] of its [`Published`] row of the broadcasts
/// `published` (from zero, over its neighbours in order). On a large graph the rows of
/// random neighbours miss the cache; a loop of these sums alone keeps many misses in
/// flight, where the tick's work between one follower's loads and the next's kept few.
pub(crate) fn neighbour_sums<const M: usize>(
    graph: &Graph,
    m: usize,
    range: core::ops::Range<usize>,
    published: &[f64],
    out: &mut Vec<f64>,
) {
    let m = dim::<M>(m);
    let len = 2 * m * range.len();
    if out.len() < len {
        out.resize(len, 0.0);
    }
    let sums = &mut out[..len];
    sums.fill(0.0);
    // All the rows' edges in one loop, each added to its receiver's sums: in a row's
    // order, so every sum runs over its follower's neighbours in the order
    // `Neighbourhood::weighted_sums` takes them. One loop, not one per row: a row's
    // length (a random graph's in-degree) is no branch to mispredict, which would cancel
    // the neighbours' loads already under way.
    let edges = graph.rows()[range.start]..graph.rows()[range.end];
    let (cols, weights) = (
        &graph.cols()[edges.clone()],
        &graph.weights()[edges.clone()],
    );
    let receivers = &graph.receivers()[edges];
    let edges = cols.iter().zip(weights).zip(receivers);
    if M == 1 {
        // The table and the sums as pairs: one bounds check per edge on each index.
        let (pairs, _) = published.as_chunks::<2>();
        let (acc, _) = sums.as_chunks_mut::<2>();
        for ((&j, &a), &i) in edges {
            let [bx, bv] = pairs[j];
            let s = &mut acc[i as usize - range.start];
            s[0] += a * bx;
            s[1] += a * bv;
        }
        return;
    }
    for ((&j, &a), &i) in edges {
        let (bx, bv) = published[2 * m * j..2 * m * (j + 1)].split_at(m);
        let li = i as usize - range.start;
        let (sx, sv) = sums[2 * m * li..2 * m * (li + 1)].split_at_mut(m);
        for c in 0..m {
            sx[c] += a * bx[c];
            sv[c] += a * bv[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sums of many rows in one loop against each follower's own
    /// [`Neighbourhood::weighted_sums`], bit for bit: rows empty and long, weights not 1,
    /// m = 1 and 3, ranges that start and end anywhere.
    #[test]
    fn neighbour_sums_are_each_followers_weighted_sums() {
        let n = 40;
        let mut edges = Vec::new();
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 33
        };
        for i in 1..=n {
            let degree = next() % 7; // 0 to 6 in-neighbours
            let mut from: Vec<usize> = (0..degree).map(|_| 1 + (next() as usize % n)).collect();
            from.sort_unstable();
            from.dedup();
            for j in from.into_iter().filter(|&j| j != i) {
                edges.push((i, j, 0.25 + (next() % 1000) as f64 / 337.0));
            }
        }
        let graph = Graph::from_edges(n, &edges, &vec![1.0; n]).expect("a valid graph");
        assert!((0..n).any(|i| graph.row(i).is_empty()), "some row is empty");
        for m in [1, 3] {
            let table: Vec<f64> = (0..2 * m * n)
                .map(|_| (next() % 20_001) as f64 / 1e3 - 10.0)
                .collect();
            for range in [0..n, 0..1, 5..17, 17..n, 9..9] {
                let mut flat = vec![f64::NAN; 1]; // grown, and its old values overwritten
                if m == 1 {
                    neighbour_sums::<1>(&graph, m, range.clone(), &table, &mut flat);
                } else {
                    neighbour_sums::<DYNAMIC_M>(&graph, m, range.clone(), &table, &mut flat);
                }
                for (li, i) in range.clone().enumerate() {
                    let r = graph.row(i);
                    let row = Published::<DYNAMIC_M> {
                        m,
                        cols: &graph.cols()[r.clone()],
                        weights: &graph.weights()[r],
                        b: &table,
                    };
                    let (mut sx, mut sv) = (vec![0.0; m], vec![0.0; m]);
                    row.weighted_sums(&mut sx, &mut sv);
                    let got = &flat[2 * m * li..2 * m * (li + 1)];
                    let want: Vec<u64> = sx.iter().chain(&sv).map(|v| v.to_bits()).collect();
                    let got: Vec<u64> = got.iter().map(|v| v.to_bits()).collect();
                    assert_eq!(got, want, "m = {m}, follower {i} of {range:?}");
                }
            }
        }
    }
}
