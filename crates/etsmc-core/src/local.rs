//! The distributed `local` law (README, "Where we deviate from the paper, and why"): one
//! tick of one agent.
//!
//! [`local_tick`] is the implementation of the law. The microcontroller
//! [`Agent`](crate::Agent) calls it on its fixed arrays; the simulation harness calls it
//! on views into its flat buffers, so both compute the same numbers. The one restatement
//! is the harness's tick of blocks of one-dimensional followers (`sim/local_block.rs`),
//! which writes this arithmetic out for one component, operation for operation, and is
//! tested byte for byte against the pass that calls [`local_tick`].

use crate::error::{ConfigError, finite, non_negative};
use crate::reaching::ReachingLaw;
use crate::real::{Real, copy_short as copy};
use crate::rule::{SignalKind, TriggerParams};
use crate::trigger::{Decision, TriggerState};

/// An agent's own model: the drift `f_i(t, x)` of `dx/dt = f_i(t, x) + u + d`.
pub trait Dynamics<T> {
    /// Writes `f_i(t, x)` into `out` (same length as `x`).
    fn drift(&self, t: T, x: &[T], out: &mut [T]);
}

impl<T, F: Fn(T, &[T], &mut [T])> Dynamics<T> for F {
    #[inline]
    fn drift(&self, t: T, x: &[T], out: &mut [T]) {
        self(t, x, out)
    }
}

/// The last broadcasts an agent has received from its in-neighbours.
pub trait Neighbourhood<T> {
    /// Calls `f(a_ij, x_hat_j, v_hat_j)` for every in-neighbour `j`, where `x_hat_j` is
    /// the broadcast state (offset removed) and `v_hat_j` the broadcast velocity.
    fn for_each_neighbour(&self, f: impl FnMut(T, &[T], &[T]));

    /// `ref_x = sum_j a_ij x_hat_j` and `ref_v = sum_j a_ij v_hat_j` (length m each), each
    /// sum from zero over the in-neighbours in their order. A neighbourhood that holds the
    /// sums already (the harness's, summed for many agents in one pass) overrides it with
    /// the same numbers.
    #[inline(always)]
    fn weighted_sums(&self, ref_x: &mut [T], ref_v: &mut [T])
    where
        T: Real,
    {
        for (x, v) in ref_x.iter_mut().zip(ref_v.iter_mut()) {
            (*x, *v) = (T::zero(), T::zero());
        }
        self.for_each_neighbour(|a, xh, vh| {
            for j in 0..ref_x.len() {
                ref_x[j] += a * xh[j];
                ref_v[j] += a * vh[j];
            }
        });
    }
}

/// The leader's current state and nominal velocity, read by pinned followers.
#[derive(Debug, Clone, Copy)]
pub struct LeaderView<'a, T> {
    /// `x0(t)`.
    pub x0: &'a [T],
    /// `v0(t, x0)` (the leader's disturbance is unknown to followers).
    pub v0: &'a [T],
}

/// Per-agent constants of the local law, validated once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalLaw<T> {
    reaching: ReachingLaw<T>,
    /// `d_i + b_i`, `> 0`.
    weight: T,
    /// Pinning gain `b_i`.
    pin: T,
    signal: SignalKind,
}

impl<T: Real> LocalLaw<T> {
    /// `in_degree` is `d_i = sum_j a_ij`, `pin` is `b_i`. An agent that hears nobody
    /// (`d_i + b_i = 0`) is rejected, and so is a tracking-error trigger on an
    /// agent that does not hear the leader (it cannot know `e_i`).
    pub fn new(
        reaching: ReachingLaw<T>,
        in_degree: T,
        pin: T,
        signal: SignalKind,
    ) -> Result<Self, ConfigError> {
        non_negative("in_degree", in_degree)?;
        non_negative("pinning", pin)?;
        finite("in_degree", in_degree + pin)?;
        if in_degree + pin <= T::zero() {
            return Err(ConfigError::Inconsistent {
                field: "pinning",
                reason: "the agent hears neither a neighbour nor the leader (d_i + b_i = 0)",
            });
        }
        if signal == SignalKind::Tracking && pin <= T::zero() {
            return Err(ConfigError::Inconsistent {
                field: "signal",
                reason: "a tracking-error trigger needs the leader's state, but this agent is not pinned; use signal = \"sigma\"",
            });
        }
        Ok(Self {
            reaching,
            weight: in_degree + pin,
            pin,
            signal,
        })
    }

    /// [`LocalLaw::new`] without the checks, for a caller that ran them once already (the
    /// harness rebuilds each follower's law on the fly instead of storing N of them).
    #[inline]
    #[cfg(feature = "sim")]
    pub(crate) fn unchecked(
        reaching: ReachingLaw<T>,
        in_degree: f64,
        pin: f64,
        signal: SignalKind,
    ) -> Self {
        Self {
            reaching,
            weight: T::lit(in_degree + pin),
            pin: T::lit(pin),
            signal,
        }
    }

    /// The reaching law.
    pub fn reaching(&self) -> &ReachingLaw<T> {
        &self.reaching
    }

    /// `d_i + b_i`.
    pub fn weight(&self) -> T {
        self.weight
    }

    /// `b_i`.
    pub fn pin(&self) -> T {
        self.pin
    }

    /// The trigger's signal.
    pub fn signal(&self) -> SignalKind {
        self.signal
    }
}

/// What an agent keeps between ticks, as views into the caller's storage (length m each).
pub struct LocalMemory<'a, T> {
    /// The held control `u_i`.
    pub u: &'a mut [T],
    /// The trigger signal at the last event.
    pub s_ref: &'a mut [T],
    /// The state part of the agent's own last broadcast, `x_i - alpha_i`.
    pub bx: &'a mut [T],
    /// The velocity part of the agent's own last broadcast, `f_i + u_i`.
    pub bv: &'a mut [T],
}

/// Scratch space for one tick (length m each); its contents after the tick are
/// `sigma` (the local sliding variable), `s` and `sdot` (the trigger signal and its rate).
pub struct LocalScratch<'a, T> {
    /// The local sliding variable `sigma_i`.
    pub sigma: &'a mut [T],
    /// Its rate `(d_i + b_i) x' - sum_j a_ij v_hat_j - b_i v0`.
    pub sigma_dot: &'a mut [T],
    /// The trigger signal.
    pub s: &'a mut [T],
    /// The trigger signal's rate.
    pub s_dot: &'a mut [T],
    /// `sum_j a_ij v_hat_j + b_i v0`, then the drift.
    pub ref_v: &'a mut [T],
    /// `sum_j a_ij x_hat_j + b_i x0`.
    pub ref_x: &'a mut [T],
}

/// Inputs of one tick.
pub struct LocalInput<'a, T> {
    /// Time `t`.
    pub t: T,
    /// The agent's own state.
    pub x: &'a [T],
    /// The agent's measured velocity (the true right-hand side under the held control).
    pub xdot: &'a [T],
    /// The formation offset `alpha_i`.
    pub alpha: &'a [T],
    /// The leader, if the agent is pinned (`b_i > 0`).
    pub leader: Option<LeaderView<'a, T>>,
    /// `true` for the initial sample at `t = 0` (fires with reason `init`).
    pub init: bool,
    /// The trigger's [`TriggerParams::time_threshold`] at `t` when the caller computed it
    /// (once for all the agents with the same parameters); `None`: computed here.
    pub time_threshold: Option<T>,
}

/// One tick of the local law: sliding variable, trigger, and on an event the new held
/// control and the broadcast. Infallible and allocation-free; `drift` writes `f_i(t, x)`
/// and is called only when the agent fires. The trigger comes as its parameters and its
/// state ([`Trigger::split`](crate::Trigger::split)), so that a harness can keep the
/// parameters once for many agents.
#[inline(always)] // the harness's pass is compiled per rule (sim/local_pass.rs)
pub fn local_tick<T: Real, N: Neighbourhood<T> + ?Sized>(
    law: &LocalLaw<T>,
    (params, trigger): (&TriggerParams<T>, &mut TriggerState<T>),
    mem: LocalMemory<'_, T>,
    scratch: LocalScratch<'_, T>,
    nbrs: &N,
    input: LocalInput<'_, T>,
    drift: impl FnOnce(T, &[T], &mut [T]),
) -> Decision<T> {
    let decide = OnTime {
        params,
        trigger,
        t: input.t,
        init: input.init,
        time_threshold: input.time_threshold,
    };
    local_tick_deciding(law, mem, scratch, nbrs, input, decide, drift)
}

/// How [`local_tick_deciding`] gets the trigger's decision from the signal `s`, its rate
/// `s_dot` and its value `s_ref` at the last event: a closure (the
/// [`Agent`](crate::Agent)'s, on its tick clock) or [`local_tick`]'s [`OnTime`] (a type
/// of its own rather than a closure, so that each copy of a pass compiled per rule
/// inlines its own decision).
pub(crate) trait Decide<T> {
    /// The decision.
    fn decide(self, s: &[T], s_dot: &[T], s_ref: &[T]) -> Decision<T>;
}

impl<T, F: FnOnce(&[T], &[T], &[T]) -> Decision<T>> Decide<T> for F {
    #[inline(always)]
    fn decide(self, s: &[T], s_dot: &[T], s_ref: &[T]) -> Decision<T> {
        self(s, s_dot, s_ref)
    }
}

/// [`local_tick`]'s decision: the trigger's `init` at the first sample, else its
/// `step_with` at `t` (with the time-only threshold given, or computed here).
struct OnTime<'a, T> {
    params: &'a TriggerParams<T>,
    trigger: &'a mut TriggerState<T>,
    t: T,
    init: bool,
    time_threshold: Option<T>,
}

impl<T: Real> Decide<T> for OnTime<'_, T> {
    #[inline(always)]
    fn decide(self, s: &[T], s_dot: &[T], s_ref: &[T]) -> Decision<T> {
        let (params, t) = (self.params, self.t);
        if self.init {
            self.trigger.init(params, t, s)
        } else {
            let tt = self
                .time_threshold
                .unwrap_or_else(|| params.time_threshold(t));
            self.trigger.step_with(params, tt, t, s, s_dot, s_ref)
        }
    }
}

/// [`local_tick`] with the trigger's decision made by `decide` (the
/// [`Agent`](crate::Agent) decides on its tick clock); `input.init` and
/// `input.time_threshold` are left to `decide`.
#[inline(always)] // the harness's pass is compiled per rule (sim/local_pass.rs)
pub(crate) fn local_tick_deciding<T: Real, N: Neighbourhood<T> + ?Sized>(
    law: &LocalLaw<T>,
    mem: LocalMemory<'_, T>,
    mut scratch: LocalScratch<'_, T>,
    nbrs: &N,
    input: LocalInput<'_, T>,
    decide: impl Decide<T>,
    drift: impl FnOnce(T, &[T], &mut [T]),
) -> Decision<T> {
    local_signal(law, &mut scratch, nbrs, &input);
    let decision = decide.decide(scratch.s, scratch.s_dot, mem.s_ref);
    if decision.fired {
        copy(mem.s_ref, scratch.s);
        local_control(law, mem, &mut scratch, &input, drift);
    }
    decision
}

/// The first half of [`local_tick`]: the sliding variable, the trigger signal and their
/// rates into `scratch` (`ref_x`, `ref_v`: the neighbours' and leader's weighted
/// broadcasts). The located harness calls it on its own to watch `g` between events.
#[inline(always)] // the harness's pass is compiled per rule (sim/local_pass.rs)
pub(crate) fn local_signal<T: Real, N: Neighbourhood<T> + ?Sized>(
    law: &LocalLaw<T>,
    scratch: &mut LocalScratch<'_, T>,
    nbrs: &N,
    input: &LocalInput<'_, T>,
) {
    let LocalScratch {
        sigma,
        sigma_dot,
        s,
        s_dot,
        ref_v,
        ref_x,
    } = scratch;
    let m = input.x.len();
    nbrs.weighted_sums(&mut ref_x[..m], &mut ref_v[..m]);
    if let Some(ld) = input.leader {
        for j in 0..m {
            ref_x[j] += law.pin * ld.x0[j];
            ref_v[j] += law.pin * ld.v0[j];
        }
    }
    for j in 0..m {
        sigma[j] = law.weight * (input.x[j] - input.alpha[j]) - ref_x[j];
        sigma_dot[j] = law.weight * input.xdot[j] - ref_v[j];
    }
    match (law.signal, input.leader) {
        (SignalKind::Tracking, Some(ld)) => {
            for j in 0..m {
                s[j] = input.x[j] - input.alpha[j] - ld.x0[j];
                s_dot[j] = input.xdot[j] - ld.v0[j];
            }
        }
        // LocalLaw::new rejects a tracking signal on an unpinned agent; a caller that
        // omits the leader anyway gets the sliding variable.
        _ => {
            copy(s, sigma);
            copy(s_dot, sigma_dot);
        }
    }
}

/// The second half of [`local_tick`], on an event: the new held control and the agent's
/// broadcast from the `scratch` that [`local_signal`] filled (its `ref_x` and `ref_v` are
/// overwritten).
#[inline(always)] // the harness's pass is compiled per rule (sim/local_pass.rs)
pub(crate) fn local_control<T: Real>(
    law: &LocalLaw<T>,
    mem: LocalMemory<'_, T>,
    scratch: &mut LocalScratch<'_, T>,
    input: &LocalInput<'_, T>,
    drift: impl FnOnce(T, &[T], &mut [T]),
) {
    let m = input.x.len();
    let (ref_x, ref_v) = (&mut *scratch.ref_x, &mut *scratch.ref_v);
    // u = -f + (sum a v_hat + b v0 - r(sigma)) / (d + b); ref_x is reused for r(sigma).
    law.reaching.apply(scratch.sigma, ref_x);
    let inv = T::one() / law.weight;
    for j in 0..m {
        ref_x[j] = (ref_v[j] - ref_x[j]) * inv;
    }
    drift(input.t, input.x, ref_v);
    for j in 0..m {
        mem.u[j] = ref_x[j] - ref_v[j];
        mem.bx[j] = input.x[j] - input.alpha[j];
        mem.bv[j] = ref_v[j] + mem.u[j];
    }
}
