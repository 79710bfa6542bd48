//! The `local` law's tick for followers in one dimension that share one trigger, a
//! block of [`B`] followers at a time (README, Performance). First the arithmetic of
//! [`local_tick`](crate::local_tick) and of the trigger's rule for every lane of the
//! block, without a branch, so that the compiler keeps the lanes in vectors; then each
//! lane's control, broadcast, trigger state, statistics and event, in follower order.
//! The rule's formulas are the trigger's own (`TriggerParams::measure` and `fires`, the
//! interval tests, `ReachingLaw::scalar_with`); the arithmetic of `local_signal`,
//! `local_control` and `error_sample` is restated here for one component, operation for
//! operation, so the numbers are those of the per-follower pass in `local_pass.rs`,
//! which takes the dynamic rule, m > 1, several triggers, another `tau` and the initial
//! sample. The test below runs swarms through both and compares every byte;
//! `tests/harness.rs` runs the harness against the agent loop and `tests/hand_swarm.rs`
//! against a hand-written swarm.

use super::{LocalChunk, LocalView};
use crate::reaching::ReachingLaw;
use crate::real::elapsed_reached;
use crate::rule::{Rule, SignalKind, TriggerParams};
use crate::sim::event_columns::EventSink;
use crate::sim::kernels::log_event;
use crate::trigger::{Decision, Elapsed, Reason};

/// Followers of one block: the lanes the compiler keeps side by side.
const B: usize = 8;

/// A block's values, one per lane.
type Lanes = [f64; B];

/// Whether [`block_pass`] takes the followers of a chunk that share `params`: one
/// dimension, a trigger whose state is its last event (not the dynamic rule's internal
/// variable), past the initial sample, and the reaching law's `tau = 1/2` (its power a
/// square root, cheap enough to take in every lane at every tick; `powf` for another
/// `tau` is taken only by the followers that fire, in the per-follower pass).
#[inline(always)]
pub(super) fn takes(m: usize, params: &TriggerParams<f64>, init: bool, root: bool) -> bool {
    #[cfg(test)]
    if tests::OFF.get() {
        return false;
    }
    m == 1 && root && !init && !matches!(params.rule, Rule::Dynamic { .. })
}

/// What a block's lanes read, one value per follower.
#[derive(Default)]
struct Inputs {
    x: Lanes,
    xdot: Lanes,
    alpha: Lanes,
    f: Lanes,
    /// The control held over the step that just ended.
    u: Lanes,
    s_ref: Lanes,
    /// The neighbour sums `sum_j a_ij x_hat_j` and `sum_j a_ij v_hat_j`.
    sum_x: Lanes,
    sum_v: Lanes,
    degree: Lanes,
    pin: Lanes,
    /// The time of each follower's last event.
    t_last: Lanes,
}

/// What the arithmetic gives each lane: its error sample, its decision, and the control
/// and broadcast it takes if it fires.
#[derive(Default)]
struct Outputs {
    e: Lanes,
    err: Lanes,
    effort: Lanes,
    sigma: Lanes,
    /// The trigger signal (kept as `s_ref` on an event).
    s: Lanes,
    signal: Lanes,
    g: Lanes,
    threshold: Lanes,
    /// The rule fired past the dwell time; the heartbeat is due.
    rule: [bool; B],
    heartbeat: [bool; B],
    control: Lanes,
    bx: Lanes,
    bv: Lanes,
}

/// The constants of a tick: the leader, the trigger, the reaching law.
struct Tick<'a> {
    t: f64,
    dt: f64,
    x0: f64,
    v0: f64,
    params: &'a TriggerParams<f64>,
    /// The trigger's time-only threshold at `t`.
    tt: f64,
    reaching: ReachingLaw<f64>,
}

impl Tick<'_> {
    /// The arithmetic of every lane: what `error_sample`, `local_signal`, the trigger's
    /// `step_with` and `local_control` compute for one follower, in the same order.
    #[inline(always)]
    fn lanes(&self, a: &Inputs, o: &mut Outputs) {
        let (params, t, x0, v0) = (self.params, self.t, self.x0, self.v0);
        let tracking = params.signal() == SignalKind::Tracking;
        for l in 0..B {
            let (x, xdot, alpha) = (a.x[l], a.xdot[l], a.alpha[l]);
            let (pin, weight) = (a.pin[l], a.degree[l] + a.pin[l]);
            let pinned = pin > 0.0;
            o.e[l] = x - x0 - alpha;
            o.err[l] = o.e[l].abs();
            o.effort[l] = a.u[l].abs() * self.dt;
            let rx = if pinned {
                a.sum_x[l] + pin * x0
            } else {
                a.sum_x[l]
            };
            let rv = if pinned {
                a.sum_v[l] + pin * v0
            } else {
                a.sum_v[l]
            };
            let sigma = weight * (x - alpha) - rx;
            let sigma_dot = weight * xdot - rv;
            let tracks = tracking & pinned;
            let s = if tracks { x - alpha - x0 } else { sigma };
            let sd = if tracks { xdot - v0 } else { sigma_dot };
            let elapsed = t - a.t_last[l];
            let clock = Elapsed {
                since_event: elapsed,
                since_tick: 0.0,
                period: match params.rule {
                    Rule::Periodic { h } => elapsed_reached(elapsed, h),
                    _ => false,
                },
                dwell: elapsed_reached(elapsed, params.min_interval),
                heartbeat: elapsed_reached(elapsed, params.max_interval),
            };
            let one = core::slice::from_ref;
            let (value, threshold, signal, _) =
                params.measure(self.tt, elapsed, 0.0, one(&s), one(&sd), one(&a.s_ref[l]));
            let g = value - threshold;
            (o.rule[l], o.heartbeat[l]) = params.fires(&clock, g);
            (o.sigma[l], o.s[l], o.signal[l]) = (sigma, s, signal);
            (o.g[l], o.threshold[l]) = (g, threshold);
            let r = self.reaching.scalar_with(sigma, |p| p.sqrt());
            o.control[l] = (rv - r) * (1.0 / weight) - a.f[l];
            o.bx[l] = x - alpha;
            o.bv[l] = a.f[l] + o.control[l];
        }
    }
}

/// One tick of the `local` law for followers `i0..` (m = 1, `tau = 1/2`), all with the
/// trigger `params` whose time-only threshold is `tt`, when [`takes`] holds; `sums` holds the
/// chunk's neighbour sums (`kernels::neighbour_sums`: follower `li`'s at `2 li`, `2 li + 1`).
#[inline(always)]
pub(super) fn block_pass<S: EventSink>(
    v: &LocalView<'_>,
    i0: usize,
    c: LocalChunk<'_>,
    mut log: Option<&mut S>,
    (params, tt): (&TriggerParams<f64>, f64),
    sums: &[f64],
) {
    let sc = v.sc;
    let n = c.triggers.len();
    let tick = Tick {
        t: v.t,
        dt: sc.dt,
        x0: v.x[0],
        v0: v.f[0],
        params,
        tt,
        reaching: sc.reaching,
    };
    let own = i0 + 1..i0 + 1 + n;
    let (xs, xdots, fs) = (&v.x[own.clone()], &v.xdot[own.clone()], &v.f[own]);
    let alphas = &sc.offsets[i0..i0 + n];
    let graph = sc.graph();
    let (degrees, pins) = (&graph.in_degree()[i0..i0 + n], &graph.pinning()[i0..i0 + n]);
    let mine = &v.published[2 * i0..2 * (i0 + n)];
    let sums = &sums[..2 * n];
    let (triggers, stats, next) = (
        &mut c.triggers[..n],
        &mut c.stats[..n],
        &mut c.next[..2 * n],
    );
    let (u, s_ref) = (&mut c.u[..n], &mut c.s_ref[..n]);
    let (sigma, e) = (&mut c.sigma[..n], &mut c.e[..n]);
    let (t, k) = (v.t, v.k);
    let tail = 2 * k >= sc.steps;
    let (mut a, mut o) = (Inputs::default(), Outputs::default());
    for b0 in (0..n).step_by(B) {
        // A last block of fewer followers reads its lanes' values and leaves the rest of
        // the lanes as the previous block left them (their results are not used).
        let len = B.min(n - b0);
        let r = b0..b0 + len;
        let load = |dst: &mut Lanes, src: &[f64]| dst[..len].copy_from_slice(&src[r.clone()]);
        load(&mut a.x, xs);
        load(&mut a.xdot, xdots);
        load(&mut a.alpha, alphas);
        load(&mut a.f, fs);
        load(&mut a.u, u);
        load(&mut a.s_ref, s_ref);
        load(&mut a.degree, degrees);
        load(&mut a.pin, pins);
        for (l, pair) in sums[2 * b0..2 * (b0 + len)].chunks_exact(2).enumerate() {
            (a.sum_x[l], a.sum_v[l]) = (pair[0], pair[1]);
        }
        for (l, state) in triggers[r.clone()].iter().enumerate() {
            a.t_last[l] = state.last_event();
        }
        tick.lanes(&a, &mut o);
        for l in 0..len {
            let i = b0 + l;
            let fired = o.rule[l] | o.heartbeat[l];
            triggers[i].ticked(t, fired);
            let (bx, bv) = if fired {
                s_ref[i] = o.s[l];
                u[i] = o.control[l];
                (o.bx[l], o.bv[l])
            } else {
                (mine[2 * i], mine[2 * i + 1])
            };
            (next[2 * i], next[2 * i + 1]) = (bx, bv);
            if v.keep {
                (e[i], sigma[i]) = (o.e[l], o.sigma[l]);
            }
            let st = &mut stats[i];
            st.effort += o.effort[l];
            st.observe(k, o.err[l], tail, sc.settle_tol);
            let d = Decision {
                fired,
                reason: Reason::of_flags((o.rule[l], o.heartbeat[l])),
                signal: o.signal[l],
                g: o.g[l],
                threshold: o.threshold[l],
            };
            log_event(i0 + i, (t, k), &d, st, &u[i..i + 1], log.as_deref_mut());
        }
    }
}

#[cfg(test)]
mod tests {
    use std::format;
    use std::string::{String, ToString};
    use std::sync::atomic::AtomicBool;

    use crate::sim::wide::tests::swarm;
    use crate::sim::{TriggerDesc, run_with};

    std::thread_local! {
        /// `true`: the `local` pass takes no block on this thread.
        pub(super) static OFF: core::cell::Cell<bool> = const { core::cell::Cell::new(false) };
    }

    /// A trigger of `rule` with `params` on `signal` (its mode `mode`).
    fn trigger(rule: &str, params: &[(&str, f64)], signal: &str, mode: &str) -> TriggerDesc {
        TriggerDesc {
            rule: rule.to_string(),
            params: params.iter().map(|&(k, v)| (k.to_string(), v)).collect(),
            signal: signal.to_string(),
            mode: Some(mode.to_string()),
            min_interval: 0.0,
            max_interval: f64::INFINITY,
            own: None,
        }
    }

    /// The block pass gives the bits of the per-follower pass: a swarm's trajectory,
    /// event log and summary under every rule it takes, on the level and the gap, the
    /// sliding variable and the tracking error, with a dwell time and a heartbeat (and
    /// the dynamic rule and another `tau`, which it leaves to the per-follower pass);
    /// 300 followers and 2100 (three chunks of 1024, the later ones at offsets other
    /// than 0) leave a last block of 4; the summary alone too (no trajectory, no log).
    /// One thread: the switch is the calling thread's.
    #[test]
    fn blocks_give_the_bits_of_the_per_follower_pass() {
        let sinha = [
            ("g1", 0.8),
            ("g2", 0.05),
            ("c0", 1e-3),
            ("c1", 0.2),
            ("beta", 1.0),
        ];
        let mut with_intervals = trigger("static", &[("c0", 0.02)], "sigma", "gap");
        (with_intervals.min_interval, with_intervals.max_interval) = (0.004, 0.02);
        let cases = [
            (trigger("sinha2017", &sinha, "sigma", "gap"), 0.5),
            (trigger("sinha2017", &sinha, "sigma", "level"), 0.5),
            (trigger("sinha2017", &sinha, "sigma", "gap"), 0.6),
            (trigger("sinha2017", &sinha, "tracking", "level"), 0.5),
            (trigger("periodic", &[("h", 0.005)], "sigma", "gap"), 0.5),
            (with_intervals, 0.5),
            (
                trigger("relative", &[("delta", 0.5), ("c0", 1e-3)], "sigma", "gap"),
                0.5,
            ),
            (
                trigger(
                    "decaying",
                    &[("c0", 1e-3), ("c1", 0.05), ("beta", 1.0)],
                    "tracking",
                    "gap",
                ),
                0.5,
            ),
            (
                trigger(
                    "dynamic",
                    &[
                        ("delta", 0.5),
                        ("lambda", 2.0),
                        ("theta", 1.0),
                        ("eta0", 0.01),
                    ],
                    "sigma",
                    "gap",
                ),
                0.5,
            ),
        ];
        let stop = AtomicBool::new(false);
        for (q, (trig, tau)) in cases.into_iter().enumerate() {
            // Three chunks and the summary alone on the two first cases only (each takes
            // a while unoptimized).
            let sizes: &[(usize, bool)] = if q < 2 {
                &[(300, true), (2100, true), (300, false)]
            } else {
                &[(300, true)]
            };
            for &(n, record) in sizes {
                let name = format!(
                    "{} {} {} tau {tau}, n {n}, recording {record}",
                    trig.rule,
                    trig.signal,
                    trig.mode.clone().unwrap_or_default()
                );
                let mut desc = swarm(n, &trig.signal);
                (desc.trigger, desc.tau) = (trig.clone(), tau);
                desc.t_end = if n > 1000 { 0.04 } else { 0.15 };
                (desc.recording.trajectory, desc.recording.events) = (record, record);
                let sc = desc.build().expect("the swarm is valid");
                let blocks = run_with(&sc, Some(1), &stop).expect("the swarm runs");
                OFF.set(true);
                let each = run_with(&sc, Some(1), &stop);
                OFF.set(false);
                let each = each.expect("the swarm runs");
                let events: u64 = blocks.summary.events.iter().sum();
                assert!(
                    events > 2 * n as u64,
                    "{name}: too few events to compare: {events}"
                );
                let (a, b): (String, String) = (format!("{blocks:?}"), format!("{each:?}"));
                // `{:?}` writes every f64 so that it reads back to the same bits.
                assert!(a == b, "{name}: the block pass differs");
            }
        }
    }
}
