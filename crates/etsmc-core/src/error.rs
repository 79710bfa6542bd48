//! Configuration errors of the core. Every check happens once, when parameters are built.

use core::fmt;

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

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NotFinite { field, value })
    }
}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value,
            expected: "> 0",
        })
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value,
            expected: ">= 0",
        })
    }
}

/// Checks that `value` is `>= 0`, allowing `+inf` (a heartbeat that never beats).
pub(crate) fn non_negative_or_inf(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_nan() || value == f64::NEG_INFINITY {
        return Err(ConfigError::NotFinite { field, value });
    }
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value,
            expected: ">= 0",
        })
    }
}
