//! The keyword arguments `threads` and `memory_budget` of `simulate` and `sweep`, taken
//! as any Python object and checked here, so that a bad value is a `ConfigError` naming
//! the argument and the value (never an `OverflowError` or `TypeError` from the
//! conversion, and never a bool taken as 0 or 1).

use etsmc_core::sim::{MAX_THREADS, SimError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};

use crate::errors::Error;

/// The largest `memory_budget` accepted, in bytes (2**63: far above any machine, and
/// every estimate compares with it without overflow).
pub const MAX_BUDGET: u64 = 1 << 63;

/// The value as an error message shows it: its repr, shortened when long (a huge int
/// whose repr Python refuses is described by its size).
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let kind = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| String::from("object"));
    let shown = match obj.repr() {
        Ok(r) => {
            let r = r.to_string();
            let chars: Vec<char> = r.chars().collect();
            if chars.len() > 60 {
                let head: String = chars[..24].iter().collect();
                let tail: String = chars[chars.len() - 12..].iter().collect();
                format!("{head}...{tail} ({} characters)", chars.len())
            } else {
                r
            }
        }
        Err(_) => match obj.call_method0("bit_length") {
            Ok(bits) => format!("an integer of {bits} bits"),
            Err(_) => String::from("a value without a repr"),
        },
    };
    format!("{shown} ({kind})")
}

/// An integer: a Python int (not a bool) or an object with `__index__` (numpy
/// integers; not numpy's bool).
fn integer<'py>(obj: &Bound<'py, PyAny>) -> Option<Bound<'py, PyInt>> {
    if obj.is_instance_of::<PyBool>() {
        return None;
    }
    if let Ok(i) = obj.cast::<PyInt>() {
        return Some(i.clone());
    }
    let kind = obj.get_type().name().ok()?.to_string();
    if kind == "bool_" || kind == "bool" {
        return None;
    }
    obj.call_method0("__index__")
        .ok()?
        .cast_into::<PyInt>()
        .ok()
}

fn refuse<T>(field: &str, message: String) -> PyResult<T> {
    Err(Error::from(SimError::config(field, message)).into())
}

/// `threads`: None (all cores) or an integer from 1 to [`MAX_THREADS`].
pub fn threads(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(obj) = obj else {
        return Ok(None);
    };
    let wanted = format!("an integer from 1 to {MAX_THREADS} (or None for all cores)");
    let Some(i) = integer(obj) else {
        return refuse(
            "threads",
            format!("must be {wanted}, got {}", describe(obj)),
        );
    };
    match i.extract::<i64>() {
        Ok(t) if (1..=MAX_THREADS as i64).contains(&t) => Ok(Some(t as usize)),
        _ => refuse(
            "threads",
            format!("must be {wanted}, got {}", describe(obj)),
        ),
    }
}

/// `memory_budget`: None (no limit) or an integer number of bytes from 0 to
/// [`MAX_BUDGET`].
pub fn memory_budget(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    let Some(obj) = obj else {
        return Ok(None);
    };
    let wanted =
        format!("an integer number of bytes from 0 to 2**63 = {MAX_BUDGET} (or None for no limit)");
    let Some(i) = integer(obj) else {
        return refuse(
            "memory_budget",
            format!("must be {wanted}, got {}", describe(obj)),
        );
    };
    match i.extract::<u64>() {
        Ok(b) if b <= MAX_BUDGET => Ok(Some(b)),
        _ => refuse(
            "memory_budget",
            format!("must be {wanted}, got {}", describe(obj)),
        ),
    }
}
