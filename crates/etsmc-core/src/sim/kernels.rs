//! Per-agent kernels of the harness. Each works on a contiguous range of agents with
//! disjoint output slices, so the harness can run ranges one after another or in
//! parallel and get the same numbers either way (no value depends on another agent of
//! the same pass).

use std::vec;
use std::vec::Vec;

use super::model::Model;
use super::scenario::Scenario;
use super::stats::FollowerStats;
use crate::local::{LeaderView, LocalInput, LocalMemory, LocalScratch, Neighbourhood, local_tick};
use crate::real::norm;
use crate::trigger::{Decision, Trigger};

/// Stack room for vectors of dimension m <= `STACK_M`; larger m uses a heap buffer per call.
const STACK_M: usize = 8;

/// A small per-call scratch area of `len` values: on the stack when it fits.
struct Scratch {
    stack: [f64; 8 * STACK_M],
    heap: Vec<f64>,
}

impl Scratch {
    fn new(len: usize) -> Self {
        Self {
            stack: [0.0; 8 * STACK_M],
            heap: if len > 8 * STACK_M {
                vec![0.0; len]
            } else {
                Vec::new()
            },
        }
    }

    fn get(&mut self, len: usize) -> &mut [f64] {
        if len <= self.stack.len() {
            &mut self.stack[..len]
        } else {
            &mut self.heap[..len]
        }
    }
}

/// Per-stage caches of the model (time-only values) for one step.
pub(crate) struct StageCaches<'a> {
    pub mid: &'a [f64],
    pub end: &'a [f64],
}

/// Adds disturbance and held control: `out = drift + d + u`.
#[inline]
fn true_rate(drift: &[f64], d: &[f64], u: Option<&[f64]>, out: &mut [f64]) {
    for c in 0..out.len() {
        out[c] = drift[c] + d[c] + u.map_or(0.0, |u| u[c]);
    }
}

#[inline]
fn disturbance(model: &dyn Model, a: usize, t: f64, cache: &[f64], out: &mut [f64]) {
    if model.is_disturbed(a) {
        model.disturbance(a, t, cache, out);
    } else {
        out.fill(0.0);
    }
}

/// Evaluates agents `a0..` at the grid time `t`: nominal drift into `f`, disturbance into
/// `dtick`, true rate under the held control into `xdot` (all chunk slices).
#[allow(clippy::too_many_arguments)]
pub(crate) fn eval_tick(
    sc: &Scenario,
    t: f64,
    cache: &[f64],
    a0: usize,
    x: &[f64],
    u: &[f64],
    f: &mut [f64],
    dtick: &mut [f64],
    xdot: &mut [f64],
) {
    let m = sc.m;
    let model = &*sc.model;
    for (la, a) in (a0..a0 + f.len() / m).enumerate() {
        let r = la * m..(la + 1) * m;
        model.drift(a, t, &x[r.clone()], cache, &mut f[r.clone()]);
        disturbance(model, a, t, cache, &mut dtick[r.clone()]);
        let ua = (a > 0).then(|| &u[(a - 1) * m..a * m]);
        true_rate(&f[r.clone()], &dtick[r.clone()], ua, &mut xdot[r]);
    }
}

/// One RK4 step from `t0 = k dt` to `t1 = (k + 1) dt` for agents `a0..` (each agent's right-hand side
/// depends only on its own state, the time and its held control), then the tick
/// evaluation at the new time. `f` and `dtick` hold the values at `t0` on entry and at
/// `t1` on return. Returns the first non-finite state value, if any.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step(
    sc: &Scenario,
    (t0, t1): (f64, f64),
    caches: &StageCaches<'_>,
    a0: usize,
    x: &mut [f64],
    u: &[f64],
    f: &mut [f64],
    dtick: &mut [f64],
    xdot: &mut [f64],
) -> Option<(usize, f64)> {
    let m = sc.m;
    let dt = sc.dt;
    let h2 = 0.5 * dt;
    let model = &*sc.model;
    let mut scratch = Scratch::new(7 * m);
    let buf = scratch.get(7 * m);
    let (k1, rest) = buf.split_at_mut(m);
    let (k2, rest) = rest.split_at_mut(m);
    let (k3, rest) = rest.split_at_mut(m);
    let (k4, rest) = rest.split_at_mut(m);
    let (st, rest) = rest.split_at_mut(m);
    let (dmid, dend) = rest.split_at_mut(m);
    let mut bad = None;
    for (la, a) in (a0..a0 + x.len() / m).enumerate() {
        let r = la * m..(la + 1) * m;
        let ua = (a > 0).then(|| &u[(a - 1) * m..a * m]);
        let xa = &mut x[r.clone()];
        true_rate(&f[r.clone()], &dtick[r.clone()], ua, k1);
        disturbance(model, a, t0 + h2, caches.mid, dmid);
        for c in 0..m {
            st[c] = xa[c] + h2 * k1[c];
        }
        model.drift(a, t0 + h2, st, caches.mid, k2);
        true_rate_in_place(k2, dmid, ua);
        for c in 0..m {
            st[c] = xa[c] + h2 * k2[c];
        }
        model.drift(a, t0 + h2, st, caches.mid, k3);
        true_rate_in_place(k3, dmid, ua);
        for c in 0..m {
            st[c] = xa[c] + dt * k3[c];
        }
        disturbance(model, a, t1, caches.end, dend);
        model.drift(a, t1, st, caches.end, k4);
        true_rate_in_place(k4, dend, ua);
        let w = dt / 6.0;
        for c in 0..m {
            xa[c] += w * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c]);
            if bad.is_none() && !xa[c].is_finite() {
                bad = Some((a, xa[c]));
            }
        }
        model.drift(a, t1, xa, caches.end, &mut f[r.clone()]);
        dtick[r.clone()].copy_from_slice(dend);
        true_rate(&f[r.clone()], dend, ua, &mut xdot[r]);
    }
    bad
}

#[inline]
fn true_rate_in_place(k: &mut [f64], d: &[f64], u: Option<&[f64]>) {
    for c in 0..k.len() {
        k[c] += d[c] + u.map_or(0.0, |u| u[c]);
    }
}

/// Tracking errors, their rates and the running statistics of followers `i0..` at grid
/// index `k` (`held` is the control held over the step that just ended, for the effort).
#[allow(clippy::too_many_arguments)]
pub(crate) fn follower_pass(
    sc: &Scenario,
    k: usize,
    init: bool,
    i0: usize,
    x: &[f64],
    xdot: &[f64],
    held: &[f64],
    e: &mut [f64],
    edot: &mut [f64],
    stats: &mut [FollowerStats],
) {
    let m = sc.m;
    let tail = 2 * k >= sc.steps;
    for (li, i) in (i0..i0 + stats.len()).enumerate() {
        let r = li * m..(li + 1) * m;
        for c in 0..m {
            let q = i * m + c;
            let a = (i + 1) * m + c;
            e[r.start + c] = x[a] - x[c] - sc.offsets[q];
            edot[r.start + c] = xdot[a] - xdot[c];
        }
        let st = &mut stats[li];
        if !init {
            st.effort += norm(&held[i * m..(i + 1) * m]) * sc.dt;
        }
        st.observe(k, norm(&e[r]), tail, sc.settle_tol);
    }
}

/// In-neighbour broadcasts of one follower, read from the published table.
pub(crate) struct Published<'a> {
    pub sc: &'a Scenario,
    pub i: usize,
    pub bx: &'a [f64],
    pub bv: &'a [f64],
}

impl Neighbourhood<f64> for Published<'_> {
    #[inline]
    fn for_each_neighbour(&self, mut f: impl FnMut(f64, &[f64], &[f64])) {
        let m = self.sc.m;
        for (j, a) in self.sc.graph.neighbours(self.i) {
            f(
                a,
                &self.bx[j * m..(j + 1) * m],
                &self.bv[j * m..(j + 1) * m],
            );
        }
    }
}

/// Read-only inputs of the local-law pass.
pub(crate) struct LocalView<'a> {
    pub sc: &'a Scenario,
    pub t: f64,
    pub init: bool,
    pub x: &'a [f64],
    pub xdot: &'a [f64],
    pub f: &'a [f64],
    pub pub_x: &'a [f64],
    pub pub_v: &'a [f64],
}

/// Per-follower state the local-law pass updates (chunk slices of followers `i0..`).
pub(crate) struct LocalChunk<'a> {
    pub triggers: &'a mut [Trigger<f64>],
    pub decisions: &'a mut [Decision<f64>],
    pub u: &'a mut [f64],
    pub s_ref: &'a mut [f64],
    pub own_x: &'a mut [f64],
    pub own_v: &'a mut [f64],
    pub sigma: &'a mut [f64],
    pub sigma_dot: &'a mut [f64],
}

/// One tick of the `local` law for followers `i0..`: the same [`local_tick`] as the
/// microcontroller agent, on views into the harness's buffers.
pub(crate) fn local_pass(v: &LocalView<'_>, i0: usize, c: LocalChunk<'_>) {
    let sc = v.sc;
    let m = sc.m;
    let (x0, v0) = (&v.x[..m], &v.f[..m]);
    let mut scratch = Scratch::new(6 * m);
    let buf = scratch.get(6 * m);
    let (sg, rest) = buf.split_at_mut(m);
    let (sgd, rest) = rest.split_at_mut(m);
    let (s, rest) = rest.split_at_mut(m);
    let (sd, rest) = rest.split_at_mut(m);
    let (rv, rx) = rest.split_at_mut(m);
    for (li, i) in (i0..i0 + c.triggers.len()).enumerate() {
        let r = li * m..(li + 1) * m;
        let a = (i + 1) * m..(i + 2) * m;
        let law = &sc.locals[i];
        let leader = (law.pin() > 0.0).then_some(LeaderView { x0, v0 });
        let f_i = &v.f[a.clone()];
        c.decisions[li] = local_tick(
            law,
            &mut c.triggers[li],
            LocalMemory {
                u: &mut c.u[r.clone()],
                s_ref: &mut c.s_ref[r.clone()],
                bx: &mut c.own_x[r.clone()],
                bv: &mut c.own_v[r.clone()],
            },
            LocalScratch {
                sigma: sg,
                sigma_dot: sgd,
                s,
                s_dot: sd,
                ref_v: rv,
                ref_x: rx,
            },
            &Published {
                sc,
                i,
                bx: v.pub_x,
                bv: v.pub_v,
            },
            LocalInput {
                t: v.t,
                x: &v.x[a.clone()],
                xdot: &v.xdot[a],
                alpha: &sc.offsets[i * m..(i + 1) * m],
                leader,
                init: v.init,
            },
            |_, _, out| out.copy_from_slice(f_i),
        );
        c.sigma[r.clone()].copy_from_slice(sg);
        c.sigma_dot[r].copy_from_slice(sgd);
    }
}
