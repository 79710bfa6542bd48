//! The microcontroller agent: fixed capacity, no heap, explicit time.

use crate::error::{ConfigError, finite, non_negative};
use crate::local::{
    Dynamics, LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, Neighbourhood,
    local_tick,
};
use crate::reaching::ReachingLaw;
use crate::real::Real;
use crate::rule::TriggerParams;
use crate::trigger::{Decision, Trigger};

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

/// Validated constants of one agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentParams<T, const M: usize> {
    law: LocalLaw<T>,
    trigger: TriggerParams<T>,
    alpha: [T; M],
}

impl<T: Real, const M: usize> AgentParams<T, M> {
    /// `in_degree = sum_j a_ij`, `pin = b_i`, `alpha` the formation offset.
    pub fn new(
        reaching: ReachingLaw<T>,
        trigger: TriggerParams<T>,
        in_degree: f64,
        pin: f64,
        alpha: [f64; M],
    ) -> Result<Self, ConfigError> {
        let law = LocalLaw::new(reaching, in_degree, pin, trigger.signal())?;
        let mut a = [T::zero(); M];
        for (dst, &src) in a.iter_mut().zip(alpha.iter()) {
            *dst = T::lit(finite("offset", src)?);
        }
        Ok(Self {
            law,
            trigger,
            alpha: a,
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
        for k in 0..self.len {
            f(self.weight[k], &self.x[k], &self.v[k]);
        }
    }
}

/// A follower running the `local` law and its trigger, with state dimension `M` and
/// room for `N` in-neighbours, in fixed storage. `step` never allocates or fails.
///
/// For `f32`, `M = 1`, `N = 8` the agent takes 240 bytes (`size_of`, printed by the
/// `agent_size` test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent<T, const M: usize, const N: usize> {
    params: AgentParams<T, M>,
    trigger: Trigger<T>,
    nbrs: Slots<T, M, N>,
    x0: [T; M],
    v0: [T; M],
    u: [T; M],
    s_ref: [T; M],
    bx: [T; M],
    bv: [T; M],
}

impl<T: Real, const M: usize, const N: usize> Agent<T, M, N> {
    /// An agent with the given in-neighbour weights `a_ij` (one slot each, in order).
    /// The weights must sum to the `in_degree` given to [`AgentParams::new`].
    pub fn new(params: AgentParams<T, M>, weights: &[f64]) -> Result<Self, ConfigError> {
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
        let mut sum = T::zero();
        for (k, &w) in weights.iter().enumerate() {
            nbrs.weight[k] = T::lit(non_negative("adjacency", w)?);
            sum += nbrs.weight[k];
        }
        // Compared in T: the weights and d_i + b_i were rounded to T the same way.
        let expected = params.law.weight() - params.law.pin();
        let slack = T::lit(64.0) * T::default_epsilon() * (T::one() + expected.abs());
        if (sum - expected).abs() > slack {
            return Err(ConfigError::Inconsistent {
                field: "adjacency",
                reason: "neighbour weights do not sum to the agent's in-degree",
            });
        }
        Ok(Self {
            params,
            trigger: Trigger::new(params.trigger),
            nbrs,
            x0: zero,
            v0: zero,
            u: zero,
            s_ref: zero,
            bx: zero,
            bv: zero,
        })
    }

    /// Stores the broadcast received from the neighbour in `slot` (ignored if out of range).
    #[inline]
    pub fn receive(&mut self, slot: usize, broadcast: &Broadcast<T, M>) {
        if slot < self.nbrs.len {
            self.nbrs.x[slot] = broadcast.x;
            self.nbrs.v[slot] = broadcast.v;
        }
    }

    /// Stores the leader's current state and nominal velocity (read by pinned agents).
    #[inline]
    pub fn observe_leader(&mut self, x0: [T; M], v0: [T; M]) {
        self.x0 = x0;
        self.v0 = v0;
    }

    /// The first sample at `t0`: always fires (reason `init`).
    pub fn init<D: Dynamics<T>>(
        &mut self,
        t0: T,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
    ) -> AgentOutput<T, M> {
        self.tick(t0, x, xdot, dynamics, true)
    }

    /// One tick at time `t` with the agent's state `x` and measured velocity `xdot`.
    #[inline]
    pub fn step<D: Dynamics<T>>(
        &mut self,
        t: T,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
    ) -> AgentOutput<T, M> {
        self.tick(t, x, xdot, dynamics, false)
    }

    /// The control held now.
    pub fn control(&self) -> [T; M] {
        self.u
    }

    /// The trigger state machine.
    pub fn trigger(&self) -> &Trigger<T> {
        &self.trigger
    }

    #[inline]
    fn tick<D: Dynamics<T>>(
        &mut self,
        t: T,
        x: &[T; M],
        xdot: &[T; M],
        dynamics: &D,
        init: bool,
    ) -> AgentOutput<T, M> {
        let zero = [T::zero(); M];
        let (mut sigma, mut sigma_dot, mut s, mut s_dot, mut rv, mut rx) =
            (zero, zero, zero, zero, zero, zero);
        let leader = if self.params.law.pin() > T::zero() {
            Some(LeaderView {
                x0: &self.x0,
                v0: &self.v0,
            })
        } else {
            None
        };
        let decision = local_tick(
            &self.params.law,
            self.trigger.split(),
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
                alpha: &self.params.alpha,
                leader,
                init,
                time_threshold: None,
            },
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
