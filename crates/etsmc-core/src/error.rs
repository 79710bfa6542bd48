//! Configuration errors of the core. Every check happens once, when parameters are built.

use core::fmt;

use crate::real::Real;

/// A parameter that failed validation. Carries the field name and the offending value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigError {
    /// The value is NaN or infinite where a finite number is required.
    NotFinite {
        /// Name of the field, e.g. `"K"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The value is outside its allowed range.
    OutOfRange {
        /// Name of the field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The range required, in words, e.g. `"> 0"` or `"in (0, 1)"`.
        expected: &'static str,
    },
    /// Two fields that must agree do not (the message says how).
    Inconsistent {
        /// Name of the field.
        field: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// More neighbours than the agent's fixed capacity.
    Capacity {
        /// Name of the field.
        field: &'static str,
        /// Number requested.
        requested: usize,
        /// Fixed capacity.
        capacity: usize,
    },
}

impl ConfigError {
    /// The name of the offending field.
    pub fn field(&self) -> &'static str {
        match *self {
            ConfigError::NotFinite { field, .. }
            | ConfigError::OutOfRange { field, .. }
            | ConfigError::Inconsistent { field, .. }
            | ConfigError::Capacity { field, .. } => field,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ConfigError::NotFinite { field, value } => {
                write!(f, "{field} must be finite, got {value}")
            }
            ConfigError::OutOfRange {
                field,
                value,
                expected,
            } => write!(f, "{field} must be {expected}, got {value}"),
            ConfigError::Inconsistent { field, reason } => write!(f, "{field}: {reason}"),
            ConfigError::Capacity {
                field,
                requested,
                capacity,
            } => write!(
                f,
                "{field}: {requested} neighbours exceed the agent's capacity of {capacity}"
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Checks that `value` is finite. Generic in the agent's scalar: an `f32` agent checks
/// its parameters in `f32` (the error carries the value widened to `f64`).
pub(crate) fn finite<T: Real>(field: &'static str, value: T) -> Result<T, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NotFinite {
            field,
            value: value.to_f64(),
        })
    }
}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive<T: Real>(field: &'static str, value: T) -> Result<T, ConfigError> {
    finite(field, value)?;
    if value > T::zero() {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value: value.to_f64(),
            expected: "> 0",
        })
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative<T: Real>(field: &'static str, value: T) -> Result<T, ConfigError> {
    finite(field, value)?;
    if value >= T::zero() {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value: value.to_f64(),
            expected: ">= 0",
        })
    }
}

/// Checks that `value` is `>= 0`, allowing `+inf` (a heartbeat that never beats).
pub(crate) fn non_negative_or_inf<T: Real>(
    field: &'static str,
    value: T,
) -> Result<T, ConfigError> {
    // NaN, and -inf, are not numbers of a range.
    #[allow(clippy::eq_op)]
    let nan = value != value;
    if nan || (!value.is_finite() && value < T::zero()) {
        return Err(ConfigError::NotFinite {
            field,
            value: value.to_f64(),
        });
    }
    if value >= T::zero() {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value: value.to_f64(),
            expected: ">= 0",
        })
    }
}

/// A call an [`Agent`](crate::Agent) refuses because the agent is wired or driven wrongly.
/// The agent is left unchanged by the refused call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AgentError {
    /// `receive` named a slot beyond the agent's neighbours (a wiring bug).
    Slot {
        /// The slot given.
        slot: usize,
        /// The agent's number of neighbours (slots `0..neighbours`).
        neighbours: usize,
    },
    /// `step` before `init`.
    NotStarted,
    /// `step` at a tick that is not after the previous `init` or `step`.
    TickNotAdvancing {
        /// The tick given.
        tick: u64,
        /// The tick of the previous `init` or `step`.
        previous: u64,
    },
    /// `observe_leader` on an agent that is not pinned (`b_i = 0`): it never reads the
    /// leader, so the call is a wiring bug.
    NotPinned,
    /// `init` or `step` of a pinned agent before its first `observe_leader`.
    LeaderMissing,
}

impl fmt::Display for AgentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            AgentError::Slot { slot, neighbours } => write!(
                f,
                "slot {slot} is out of range: the agent has {neighbours} neighbour slots"
            ),
            AgentError::NotStarted => write!(f, "step before init"),
            AgentError::TickNotAdvancing { tick, previous } => {
                write!(f, "tick {tick} is not after the previous tick {previous}")
            }
            AgentError::NotPinned => {
                write!(f, "observe_leader on an agent that is not pinned (b_i = 0)")
            }
            AgentError::LeaderMissing => {
                write!(f, "a pinned agent stepped before its first observe_leader")
            }
        }
    }
}

impl core::error::Error for AgentError {}
