//! Trigger parameters whose rule the optimiser knows: how the harness specialises its
//! pass to the one trigger its followers share without a second copy of the rule's
//! formulas (benchmarks/README.md, the swarm's instructions per agent-step).
//!
//! [`TriggerParams::fixed`] hands the parameters to a job from the match arm of their
//! rule's variant, rebuilt there. A job whose [`WithParams::with`] is inlined is compiled
//! once per variant, and in each copy the matches on the rule inside
//! [`TriggerState::step_with`](crate::TriggerState::step_with) (`measure`, `decide`) fold
//! to their one arm; the formulas are still those of `trigger.rs`, called the same way.

use crate::real::Real;
use crate::rule::{Rule, TriggerParams};

/// Work to do with trigger parameters whose rule's variant is fixed in each inlined copy.
pub(crate) trait WithParams<T> {
    /// What the work returns.
    type Out;

    /// Does the work with `params` (inline it, `#[inline(always)]`, or nothing is fixed).
    fn with(self, params: TriggerParams<T>) -> Self::Out;
}

impl<T: Real> TriggerParams<T> {
    /// `job.with(self)`, called from the match arm of the rule's variant with the rule
    /// rebuilt there (the same parameters); without a dwell time and a heartbeat, from a
    /// copy of those arms where they are the constants 0 and inf, so that the interval
    /// tests fold too.
    #[inline(always)]
    pub(crate) fn fixed<J: WithParams<T>>(self, job: J) -> J::Out {
        let inf = T::one() / T::zero();
        if self.min_interval == T::zero() && self.max_interval == inf {
            let unclocked = TriggerParams {
                min_interval: T::zero(),
                max_interval: T::one() / T::zero(),
                ..self
            };
            unclocked.fixed_rule(job)
        } else {
            self.fixed_rule(job)
        }
    }

    /// [`TriggerParams::fixed`] for the rule alone.
    #[inline(always)]
    fn fixed_rule<J: WithParams<T>>(self, job: J) -> J::Out {
        let with = |rule| TriggerParams { rule, ..self };
        match self.rule {
            Rule::Sinha2017 {
                g1,
                g2,
                c0,
                c1,
                beta,
            } => job.with(with(Rule::Sinha2017 {
                g1,
                g2,
                c0,
                c1,
                beta,
            })),
            Rule::Periodic { h } => job.with(with(Rule::Periodic { h })),
            Rule::Static { c0 } => job.with(with(Rule::Static { c0 })),
            Rule::Relative { delta, c0 } => job.with(with(Rule::Relative { delta, c0 })),
            Rule::Decaying { c0, c1, beta } => job.with(with(Rule::Decaying { c0, c1, beta })),
            Rule::Dynamic {
                delta,
                lambda,
                theta,
                eta0,
            } => job.with(with(Rule::Dynamic {
                delta,
                lambda,
                theta,
                eta0,
            })),
        }
    }
}
