//! Reading the values of a scenario's tree: tables with their keys checked, numbers,
//! counts, indices, strings, lists and columns of them, vectors of m numbers and lists of
//! m expressions; each refused with a message naming its field. And the values of the
//! canonical form as the section writers write them (tables, lists of numbers and of
//! strings).

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use crate::sim::error::SimError;
use crate::sim::path::FieldPath;
use crate::sim::value::{Value, quoted, quoted_list};

pub(super) fn err(path: &FieldPath, message: impl Into<String>) -> SimError {
    SimError::config(path, message)
}

pub(super) fn wrong(path: &FieldPath, expected: &str, v: &Value) -> SimError {
    err(path, format!("expected {expected}, got {}", v.describe()))
}

/// `key`, at `path`, is not one of the keys `allowed` in the table `label`.
pub(super) fn unknown_key(path: &FieldPath, key: &str, label: &str, allowed: &[&str]) -> SimError {
    err(
        path,
        format!(
            "unknown key {} in {label}; expected one of {}",
            quoted(key),
            quoted_list(allowed)
        ),
    )
}

/// A table of the format, its unknown keys refused when it is opened.
pub(super) struct Table<'a> {
    entries: &'a [(String, Value)],
    pub(super) path: FieldPath,
}

impl<'a> Table<'a> {
    pub(super) fn open(
        v: &'a Value,
        path: FieldPath,
        label: &str,
        allowed: &[&str],
    ) -> Result<Self, SimError> {
        let Value::Table(entries) = v else {
            return Err(err(
                &path,
                format!("{label} must be a table, got {}", v.describe()),
            ));
        };
        for (key, _) in entries {
            if !allowed.contains(&key.as_str()) {
                return Err(unknown_key(&path.key(key), key, label, allowed));
            }
        }
        Ok(Table { entries, path })
    }

    /// The section `[name]` of the scenario.
    pub(super) fn section(v: &'a Value, name: &str, allowed: &[&str]) -> Result<Self, SimError> {
        Table::open(
            v,
            FieldPath::root().key(name),
            &format!("[{name}]"),
            allowed,
        )
    }

    pub(super) fn at(&self, key: &str) -> FieldPath {
        self.path.key(key)
    }

    /// The value of `key`; `None` when it is missing or `None`.
    pub(super) fn opt(&self, key: &str) -> Option<&'a Value> {
        self.get(key).filter(|v| !matches!(v, Value::Null))
    }

    pub(super) fn get(&self, key: &str) -> Option<&'a Value> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The value of a required `key` (a `None` is handed on, for its reader to refuse).
    pub(super) fn req(&self, key: &str, label: &str) -> Result<&'a Value, SimError> {
        self.get(key).ok_or_else(|| {
            err(
                &self.at(key),
                format!("missing key {} in {label}", quoted(key)),
            )
        })
    }
}

/// A real number: an integer or a float, not a bool.
pub(super) fn number(path: &FieldPath, v: &Value) -> Result<f64, SimError> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Int(i) => Ok(*i as f64),
        Value::BigInt(_) => Err(err(
            path,
            format!(
                "{} is out of range (a number needs at most 308 digits, and a finite one is what every field takes)",
                v.describe()
            ),
        )),
        _ => Err(wrong(path, "a number", v)),
    }
}

/// A non-negative integer (not a bool, not a float).
pub(super) fn count(path: &FieldPath, v: &Value) -> Result<usize, SimError> {
    match v {
        Value::Int(i) if *i >= 0 => Ok(*i as usize),
        Value::Int(i) => Err(err(path, format!("must be >= 0, got {i}"))),
        Value::BigInt(_) => Err(err(
            path,
            format!("{} is out of range (at most 2^63 - 1)", v.describe()),
        )),
        _ => Err(wrong(path, "an integer", v)),
    }
}

/// A follower or edge number: an integer, or a float with an integer value (edge
/// columns given as float arrays).
pub(super) fn index(path: &FieldPath, v: &Value) -> Result<usize, SimError> {
    match v {
        Value::Float(x) if x.fract() == 0.0 && *x >= 0.0 && *x < 2f64.powi(53) => Ok(*x as usize),
        Value::Float(_) => Err(wrong(path, "an integer", v)),
        _ => count(path, v),
    }
}

pub(super) fn string(path: &FieldPath, v: &Value) -> Result<String, SimError> {
    match v {
        Value::Str(s) => Ok(s.clone()),
        _ => Err(wrong(path, "a string", v)),
    }
}

/// An entry of the lists that a column holds as it is: a number (a float column) or a
/// follower or edge number (an index column).
pub(super) trait Entry: Copy {
    /// What a list of them is, in messages.
    const LIST: &'static str;
    /// The column of them, when `v` is one.
    fn column(v: &Value) -> Option<&[Self]>;
    /// One entry.
    fn read(path: &FieldPath, v: &Value) -> Result<Self, SimError>;
}

/// `impl Entry` for a type: its column variant of [`Value`], what a list of them is,
/// and the reader of one.
macro_rules! entry {
    ($t:ty, $column:ident, $list:literal, $read:expr) => {
        impl Entry for $t {
            const LIST: &'static str = $list;
            fn column(v: &Value) -> Option<&[$t]> {
                match v {
                    Value::$column(c) => Some(c),
                    _ => None,
                }
            }
            fn read(path: &FieldPath, v: &Value) -> Result<$t, SimError> {
                ($read)(path, v)
            }
        }
    };
}

entry!(f64, Floats, "a list of numbers", number);
entry!(u32, Indices, "a list of integers", |p: &FieldPath, v| {
    to_u32(p, index(p, v)?)
});

/// A list of entries: its column as it is, or each entry of a list (or of the other
/// column type) read; entry k is named `name(k)` in errors.
pub(super) fn list<T: Entry>(
    path: &FieldPath,
    v: &Value,
    name: impl Fn(usize) -> FieldPath,
) -> Result<Vec<T>, SimError> {
    if let Some(c) = T::column(v) {
        return Ok(c.to_vec());
    }
    match v {
        Value::List(items) => items
            .iter()
            .enumerate()
            .map(|(k, x)| T::read(&name(k), x))
            .collect(),
        Value::Floats(c) => c
            .iter()
            .enumerate()
            .map(|(k, &x)| T::read(&name(k), &Value::Float(x)))
            .collect(),
        Value::Indices(c) => c
            .iter()
            .enumerate()
            .map(|(k, &i)| T::read(&name(k), &Value::Int(i64::from(i))))
            .collect(),
        _ => Err(wrong(path, T::LIST, v)),
    }
}

pub(super) fn to_u32(path: &FieldPath, i: usize) -> Result<u32, SimError> {
    u32::try_from(i).map_err(|_| err(path, format!("must be below 2^32, got {i}")))
}

/// A number (m = 1) or a list of m numbers; `broadcast`: a number stands for all m.
pub(super) fn vector(
    path: &FieldPath,
    v: &Value,
    m: usize,
    broadcast: bool,
) -> Result<Vec<f64>, SimError> {
    if let Value::Int(_) | Value::Float(_) | Value::BigInt(_) = v {
        let x = number(path, v)?;
        return Ok(vec![x; if broadcast { m } else { 1 }]);
    }
    let out = list::<f64>(path, v, |k| path.index(k))?;
    if out.is_empty() {
        return Err(err(path, "needs at least one value, got an empty list"));
    }
    Ok(out)
}

/// One expression (m = 1; with `broadcast` one for all m) or a list of m.
pub(super) fn expressions(
    path: &FieldPath,
    v: &Value,
    m: usize,
    broadcast: bool,
) -> Result<Vec<String>, SimError> {
    let out = match v {
        Value::Str(s) if m == 1 || broadcast => vec![s.clone(); m],
        Value::Str(_) => {
            return Err(err(
                path,
                format!("m = {m}: expected a list of {m} expressions, got one string"),
            ));
        }
        Value::List(items) => items
            .iter()
            .enumerate()
            .map(|(k, x)| string(&path.index(k), x))
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err(wrong(path, "an expression (a string) or a list of them", v)),
    };
    if out.len() != m {
        return Err(err(
            path,
            format!("needs m = {m} expressions, got {}", out.len()),
        ));
    }
    Ok(out)
}

/// A string.
pub(super) fn text(s: &str) -> Value {
    Value::Str(String::from(s))
}

/// A list of numbers (a vector of m, a list of gains), one value per entry.
pub(super) fn numbers(v: &[f64]) -> Value {
    Value::List(v.iter().map(|&x| Value::Float(x)).collect())
}

/// A list of strings (expressions).
pub(super) fn texts(v: &[String]) -> Value {
    Value::List(v.iter().map(|s| text(s)).collect())
}

/// A count (`record_every`, `zeno_count`) as an integer (every count the reader gives
/// fits: it reads them from 64-bit integers).
pub(super) fn integer(n: usize) -> Value {
    Value::Int(i64::try_from(n).unwrap_or(i64::MAX))
}
