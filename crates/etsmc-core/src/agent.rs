//! The microcontroller agent: fixed capacity, no heap, time in integer ticks.

use crate::clock::TickClock;
use crate::error::{AgentError, ConfigError, finite, non_negative};
use crate::local::{
    Dynamics, LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, Neighbourhood,
    local_tick_deciding,
};
use crate::reaching::ReachingLaw;
use crate::real::Real;
use crate::rule::TriggerParams;
use crate::trigger::{Decision, Elapsed, Trigger};

/// What an agent sends at an event: its state less its offset, and its nominal velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Broadcast<T, const M: usize> {
    /// `x_i - alpha_i`.
    pub x: [T; M],
    /// `f_i(t, x_i) + u_i` (the agent does not know its disturbance).
    pub v: [T; M],
}

/// The result of one [`Agent::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentOutput<T, const M: usize> {
    /// The control to apply until the next event.
    pub u: [T; M],
    /// The trigger's decision at this tick.
    pub decision: Decision<T>,
    /// The broadcast to send, when the agent fired.
    pub broadcast: Option<Broadcast<T, M>>,
    /// The local sliding variable at this tick.
    pub sigma: [T; M],
}

/// Validated constants of one agent, apart from its neighbours (given to [`Agent::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentParams<T, const M: usize> {
    reaching: ReachingLaw<T>,
    trigger: TriggerParams<T>,
    pin: T,
    alpha: [T; M],
    dt: T,
}

impl<T: Real, const M: usize> AgentParams<T, M> {
    /// `pin = b_i >= 0` (the weight of the leader, 0 for an agent that does not hear it),
    /// `alpha` the formation offset and `dt > 0` the tick period: the agent's time is
    /// `tick * dt` and the trigger's intervals are counted in whole ticks. All in `T`:
    /// an `f32` agent is configured without `f64` arithmetic.
    pub fn new(
        reaching: ReachingLaw<T>,
        trigger: TriggerParams<T>,
        pin: T,
        alpha: [T; M],
        dt: T,
    ) -> Result<Self, ConfigError> {
        non_negative("pinning", pin)?;
        for &a in alpha.iter() {
            finite("offset", a)?;
        }
        // Checked here so that the error comes with the parameters; the agent converts.
        TickClock::new(dt, &trigger)?;
        Ok(Self {
            reaching,
            trigger,
            pin,
            alpha,
            dt,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Slots<T, const M: usize, const N: usize> {
    weight: [T; N],
    x: [[T; M]; N],
    v: [[T; M]; N],
    len: usize,
}

impl<T: Real, const M: usize, const N: usize> Neighbourhood<T> for Slots<T, M, N> {
    #[inline]
    fn for_each_neighbour(&self, mut f: impl FnMut(T, &[T], &[T])) {
        for k in 0..self.len.min(N) {
            f(self.weight[k], &self.x[k], &self.v[k]);
        }
    }
}

/// A follower running the `local` law and its trigger, with state dimension `M` and
/// room for `N` in-neighbours, in fixed storage. Its time is an integer tick count
/// (period `dt` of [`AgentParams::new`]), so the interval tests are exact on any
/// horizon, in `f32` as in `f64`. `step` never allocates; it fails only for calls in
/// the wrong order ([`AgentError`]).
///
/// For `f32`, `M = 1`, `N = 8` the agent takes 256 bytes (`size_of`, printed by the
/// `agent_size` test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent<T, const M: usize, const N: usize> {
    law: LocalLaw<T>,
    alpha: [T; M],
    trigger: Trigger<T>,
    clock: TickClock<T>,
    nbrs: Slots<T, M, N>,
    x0: [T; M],
    v0: [T; M],
    u: [T; M],
    s_ref: [T; M],
    bx: [T; M],
    bv: [T; M],
    leader_seen: bool,
}

impl<T: Real, const M: usize, const N: usize> Agent<T, M, N> {
    /// An agent with the given in-neighbour weights `a_ij >= 0` (one slot each, in
    /// order). Its in-degree `d_i` is their sum; `d_i + b_i` must be positive, and a
    /// tracking-error trigger needs `b_i > 0`.
    pub fn new(params: AgentParams<T, M>, weights: &[T]) -> Result<Self, ConfigError> {
        if weights.len() > N {
            return Err(ConfigError::Capacity {
                field: "adjacency",
                requested: weights.len(),
                capacity: N,
            });
        }
        let zero = [T::zero(); M];
        let mut nbrs = Slots {
            weight: [T::zero(); N],
            x: [zero; N],
            v: [zero; N],
            len: weights.len(),
        };
        let mut in_degree = T::zero();
        for (slot, &w) in nbrs.weight.iter_mut().zip(weights) {
            *slot = non_negative("adjacency", w)?;
            in_degree += w;
        }
        let law = LocalLaw::new(
            params.reaching,
            in_degree,
            params.pin,
            params.trigger.signal(),
        )?;
        Ok(Self {
            law,
            alpha: params.alpha,
            trigger: Trigger::new(params.trigger),
            clock: TickClock::new(params.dt, &params.trigger)?,
            nbrs,
            x0: zero,
            v0: zero,
            u: zero,
            s_ref: zero,
            bx: zero,
            bv: zero,
            leader_seen: false,
        })
    }

    /// Stores the broadcast received from the neighbour in `slot` (`0..neighbours()`);
    /// another slot is an error.
    #[inline]
    pub fn receive(&mut self, slot: usize, broadcast: &Broadcast<T, M>) -> Result<(), AgentError> {
        if slot >= self.nbrs.len || slot >= N {
            return Err(AgentError::Slot {
                slot,
                neighbours: self.nbrs.len,
            });
        }
        self.nbrs.x[slot] = broadcast.x;
        self.nbrs.v[slot] = broadcast.v;
        Ok(())
    }

    /// Stores the leader's current state and nominal velocity; an error for an agent that
    /// is not pinned (it never reads them).
    #[inline]
    pub fn observe_leader(&mut self, x0: [T; M], v0: [T; M]) -> Result<(), AgentError> {
        if self.law.pin() <= T::zero() {
            return Err(AgentError::NotPinned);
        }
        self.x0 = x0;
        self.v0 = v0;
        self.leader_seen = true;
        Ok(())
    }

    /// The first sample, at `tick` (time `tick * dt`): always fires (reason `init`).
    /// Calling it again restarts the agent's clock there.
    pub fn init<D: Dynamics<T>>(
        &mut self,
        tick: u64,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
    ) -> Result<AgentOutput<T, M>, AgentError> {
        self.require_leader()?;
        self.clock.start(tick);
        Ok(self.tick(tick, None, x, xdot, dynamics))
    }

    /// One tick at `tick`, after the previous `init` or `step` (ticks may be skipped),
    /// with the agent's state `x` and measured velocity `xdot`.
    #[inline]
    pub fn step<D: Dynamics<T>>(
        &mut self,
        tick: u64,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
    ) -> Result<AgentOutput<T, M>, AgentError> {
        let elapsed = self.clock.elapsed(tick)?;
        self.require_leader()?;
        let out = self.tick(tick, Some(elapsed), x, xdot, dynamics);
        self.clock.advance(tick, out.decision.fired);
        Ok(out)
    }

    /// The control held now.
    pub fn control(&self) -> [T; M] {
        self.u
    }

    /// The number of in-neighbours (the slots `receive` accepts).
    pub fn neighbours(&self) -> usize {
        self.nbrs.len
    }

    /// `d_i`, the sum of the neighbour weights.
    pub fn in_degree(&self) -> T {
        self.law.weight() - self.law.pin()
    }

    /// The tick period `dt`.
    pub fn dt(&self) -> T {
        self.clock.dt()
    }

    /// The tick of the last event (`None` before `init`).
    pub fn last_event_tick(&self) -> Option<u64> {
        self.clock.last_event()
    }

    /// The trigger state machine (its times are `tick * dt` in `T`).
    pub fn trigger(&self) -> &Trigger<T> {
        &self.trigger
    }

    fn require_leader(&self) -> Result<(), AgentError> {
        if self.law.pin() > T::zero() && !self.leader_seen {
            return Err(AgentError::LeaderMissing);
        }
        Ok(())
    }

    /// `elapsed` is `None` for the initial sample.
    #[inline]
    fn tick<D: Dynamics<T>>(
        &mut self,
        tick: u64,
        elapsed: Option<Elapsed<T>>,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
    ) -> AgentOutput<T, M> {
        let t = self.clock.time(tick);
        let zero = [T::zero(); M];
        let (mut sigma, mut sigma_dot, mut s, mut s_dot, mut rv, mut rx) =
            (zero, zero, zero, zero, zero, zero);
        let leader = if self.law.pin() > T::zero() {
            Some(LeaderView {
                x0: &self.x0,
                v0: &self.v0,
            })
        } else {
            None
        };
        let (params, state) = self.trigger.split();
        let decide = |s: &[T], s_dot: &[T], s_ref: &[T]| match elapsed {
            None => state.init(params, t, s),
            Some(clock) => {
                let tt = params.time_threshold(t);
                state.step_clocked(params, tt, t, clock, s, s_dot, s_ref)
            }
        };
        let decision = local_tick_deciding(
            &self.law,
            LocalMemory {
                u: &mut self.u,
                s_ref: &mut self.s_ref,
                bx: &mut self.bx,
                bv: &mut self.bv,
            },
            LocalScratch {
                sigma: &mut sigma,
                sigma_dot: &mut sigma_dot,
                s: &mut s,
                s_dot: &mut s_dot,
                ref_v: &mut rv,
                ref_x: &mut rx,
            },
            &self.nbrs,
            LocalInput {
                t,
                x,
                xdot,
                alpha: &self.alpha,
                leader,
                init: elapsed.is_none(),
                time_threshold: None,
            },
            decide,
            |t, x, out| dynamics.drift(t, x, out),
        );
        AgentOutput {
            u: self.u,
            decision,
            broadcast: decision.fired.then_some(Broadcast {
                x: self.bx,
                v: self.bv,
            }),
            sigma,
        }
    }
}
