//! Validated trigger parameters: the rule families (README, Semantics) and their options.

use crate::error::{ConfigError, non_negative, non_negative_or_inf, positive};
use crate::real::Real;

/// Which quantity a trigger watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalKind {
    /// The tracking error `e_i = x_i - x0 - alpha_i`.
    Tracking,
    /// The sliding variable `sigma_i` (local under the `local` law, `(H e)_i` otherwise).
    Sigma,
}

/// Whether the trigger sees the signal itself or its gap since the last event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalMode {
    /// The level `s_i(t)`.
    Level,
    /// The gap `s_i(t_k) - s_i(t)` since the agent's last event `t_k`.
    Gap,
}

/// A trigger rule family with its own parameters (README, Semantics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule<T> {
    /// Eq. (27): fire when `|g1 s + g2 s'^2| - (c0 + c1 exp(-beta t)) >= 0`.
    Sinha2017 {
        /// Weight of the signal, `> 0`.
        g1: T,
        /// Weight of the squared derivative, `> 0`.
        g2: T,
        /// Constant threshold, `>= 0`.
        c0: T,
        /// Decaying threshold, `>= 0`, `c0 + c1 > 0`.
        c1: T,
        /// Decay rate, `> 0`.
        beta: T,
    },
    /// Riemann sampling every `h`.
    Periodic {
        /// Period, `> 0`.
        h: T,
    },
    /// Fire when `|s| >= c0`.
    Static {
        /// Threshold, `>= 0`.
        c0: T,
    },
    /// Fire when `|eps| >= delta |s| + c0` (Tabuada 2007 style).
    Relative {
        /// Relative weight, `>= 0`.
        delta: T,
        /// Absolute floor, `>= 0`.
        c0: T,
    },
    /// Fire when `|eps| >= c0 + c1 exp(-beta t)` (Seyboth 2013 style).
    Decaying {
        /// Constant threshold, `>= 0`.
        c0: T,
        /// Decaying threshold, `>= 0`, `c0 + c1 > 0`.
        c1: T,
        /// Decay rate, `> 0`.
        beta: T,
    },
    /// Girard 2013: `eta' = -lambda eta + (delta |s| - |eps|)`, fire when
    /// `eta + theta (delta |s| - |eps|) <= 0`.
    Dynamic {
        /// Relative weight, `> 0`.
        delta: T,
        /// Decay of the internal variable, `> 0`.
        lambda: T,
        /// Weight of the instantaneous term, `>= 0`.
        theta: T,
        /// Initial internal variable, `>= 0`.
        eta0: T,
    },
}

impl<T> Rule<T> {
    /// The rule's name as used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Rule::Sinha2017 { .. } => "sinha2017",
            Rule::Periodic { .. } => "periodic",
            Rule::Static { .. } => "static",
            Rule::Relative { .. } => "relative",
            Rule::Decaying { .. } => "decaying",
            Rule::Dynamic { .. } => "dynamic",
        }
    }

    /// `true` for the rules defined on the gap `eps` and the level `s` together
    /// (`relative`, `decaying`, `dynamic`); they only accept [`SignalMode::Gap`].
    pub fn needs_gap(&self) -> bool {
        matches!(
            self,
            Rule::Relative { .. } | Rule::Decaying { .. } | Rule::Dynamic { .. }
        )
    }
}

/// A validated trigger configuration: rule, signal, mode, dwell time and heartbeat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriggerParams<T> {
    pub(crate) rule: Rule<T>,
    pub(crate) signal: SignalKind,
    pub(crate) mode: SignalMode,
    pub(crate) min_interval: T,
    pub(crate) max_interval: T,
}

fn sum_positive<T: Real>(field: &'static str, c0: T, c1: T) -> Result<(), ConfigError> {
    if c0 + c1 > T::zero() {
        Ok(())
    } else {
        Err(ConfigError::Inconsistent {
            field,
            reason: "c0 + c1 must be > 0",
        })
    }
}

impl<T: Real> TriggerParams<T> {
    fn with_rule(rule: Rule<T>) -> Self {
        let mode = if rule.needs_gap() {
            SignalMode::Gap
        } else {
            SignalMode::Level
        };
        Self {
            rule,
            signal: SignalKind::Tracking,
            mode,
            min_interval: T::zero(),
            max_interval: T::one() / T::zero(),
        }
    }

    /// The paper's rule, eq. (27).
    pub fn sinha2017(g1: T, g2: T, c0: T, c1: T, beta: T) -> Result<Self, ConfigError> {
        positive("g1", g1)?;
        positive("g2", g2)?;
        non_negative("c0", c0)?;
        non_negative("c1", c1)?;
        sum_positive("c1", c0, c1)?;
        positive("beta", beta)?;
        Ok(Self::with_rule(Rule::Sinha2017 {
            g1,
            g2,
            c0,
            c1,
            beta,
        }))
    }

    /// Periodic sampling every `h > 0`.
    pub fn periodic(h: T) -> Result<Self, ConfigError> {
        positive("h", h)?;
        Ok(Self::with_rule(Rule::Periodic { h }))
    }

    /// Fire when `|s| >= c0`.
    pub fn static_threshold(c0: T) -> Result<Self, ConfigError> {
        non_negative("c0", c0)?;
        Ok(Self::with_rule(Rule::Static { c0 }))
    }

    /// Fire when `|eps| >= delta |s| + c0`.
    pub fn relative(delta: T, c0: T) -> Result<Self, ConfigError> {
        non_negative("delta", delta)?;
        non_negative("c0", c0)?;
        Ok(Self::with_rule(Rule::Relative { delta, c0 }))
    }

    /// Fire when `|eps| >= c0 + c1 exp(-beta t)`.
    pub fn decaying(c0: T, c1: T, beta: T) -> Result<Self, ConfigError> {
        non_negative("c0", c0)?;
        non_negative("c1", c1)?;
        sum_positive("c1", c0, c1)?;
        positive("beta", beta)?;
        Ok(Self::with_rule(Rule::Decaying { c0, c1, beta }))
    }

    /// Girard's dynamic trigger.
    pub fn dynamic(delta: T, lambda: T, theta: T, eta0: T) -> Result<Self, ConfigError> {
        positive("delta", delta)?;
        positive("lambda", lambda)?;
        non_negative("theta", theta)?;
        non_negative("eta0", eta0)?;
        Ok(Self::with_rule(Rule::Dynamic {
            delta,
            lambda,
            theta,
            eta0,
        }))
    }

    /// Chooses the watched signal and its mode. `relative`, `decaying` and `dynamic`
    /// are defined on the gap and reject [`SignalMode::Level`].
    pub fn with_signal(
        mut self,
        signal: SignalKind,
        mode: SignalMode,
    ) -> Result<Self, ConfigError> {
        if self.rule.needs_gap() && mode == SignalMode::Level {
            return Err(ConfigError::Inconsistent {
                field: "mode",
                reason: "rules relative, decaying and dynamic are defined on the gap; mode must be \"gap\"",
            });
        }
        self.signal = signal;
        self.mode = mode;
        Ok(self)
    }

    /// Dwell time: the rule may not fire sooner than this after the last event.
    pub fn with_min_interval(mut self, min_interval: T) -> Result<Self, ConfigError> {
        non_negative("min_interval", min_interval)?;
        if min_interval > self.max_interval {
            return Err(ConfigError::Inconsistent {
                field: "min_interval",
                reason: "must not exceed max_interval",
            });
        }
        self.min_interval = min_interval;
        Ok(self)
    }

    /// Heartbeat: fire regardless once this long has passed since the last event
    /// (`inf` disables it).
    pub fn with_max_interval(mut self, max_interval: T) -> Result<Self, ConfigError> {
        non_negative_or_inf("max_interval", max_interval)?;
        if max_interval < self.min_interval {
            return Err(ConfigError::Inconsistent {
                field: "max_interval",
                reason: "must not be below min_interval",
            });
        }
        self.max_interval = max_interval;
        Ok(self)
    }

    /// The rule and its parameters.
    pub fn rule(&self) -> &Rule<T> {
        &self.rule
    }

    /// The part of the rule's threshold that depends on the time only:
    /// `c0 + c1 exp(-beta t)` for `sinha2017` and `decaying`, zero (unused) for the other
    /// rules. Agents that share parameters share it, so a harness computes it once per
    /// tick and hands it to [`TriggerState::step_with`](crate::TriggerState::step_with).
    #[inline]
    pub fn time_threshold(&self, t: T) -> T {
        match self.rule {
            Rule::Sinha2017 { c0, c1, beta, .. } | Rule::Decaying { c0, c1, beta } => {
                c0 + c1 * (-beta * t).exp()
            }
            _ => T::zero(),
        }
    }

    /// The watched signal.
    pub fn signal(&self) -> SignalKind {
        self.signal
    }

    /// Level or gap.
    pub fn mode(&self) -> SignalMode {
        self.mode
    }

    /// The dwell time.
    pub fn min_interval(&self) -> T {
        self.min_interval
    }

    /// The heartbeat interval (`inf` when disabled).
    pub fn max_interval(&self) -> T {
        self.max_interval
    }
}
