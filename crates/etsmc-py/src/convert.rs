//! Python objects <-> the core's scenario tree ([`Value`]): pure conversion, no checks
//! ([`value`] one way, [`to_python`] the other).
//! What a scenario may hold, and every message about it, is the core's
//! (`etsmc_core::sim::schema`); this file only says what each Python object is.
//!
//! * `None` is [`Value::Null`]: for an optional key the default, for a required one a
//!   value of the wrong type;
//! * `bool`, `int` (beyond 64 bits: kept as its digits, refused where read), `float`,
//!   `str`, numpy scalars as the Python value they stand for;
//! * dicts are tables, lists and tuples are lists;
//! * 1-D numpy arrays of float64 or of unsigned integers are read as columns, without a
//!   Python object per value; a 2-D float64 array is a list of such rows; other arrays
//!   through `tolist()`.

use etsmc_core::sim::Value;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Nesting deeper than this is refused (a scenario is at most a few levels deep; a
/// deeper tree would only cost stack).
const MAX_DEPTH: usize = 32;

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| String::from("?"))
}

fn short_repr(v: &Bound<'_, PyAny>) -> String {
    let r = v
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| String::from("<?>"));
    if r.chars().count() > 60 {
        let cut: String = r.chars().take(57).collect();
        format!("{cut}...")
    } else {
        r
    }
}

fn other(v: &Bound<'_, PyAny>) -> Value {
    Value::Other {
        type_name: type_name(v),
        text: short_repr(v),
    }
}

/// A 1-D numpy array as a column, when it is one of the column types and aligned
/// (rust-numpy requires it).
fn column(v: &Bound<'_, PyAny>) -> Option<Value> {
    fn read<T: numpy::Element + Copy>(a: &Bound<'_, PyArray1<T>>) -> Option<Vec<T>> {
        if !(a.data() as usize).is_multiple_of(core::mem::align_of::<T>()) {
            return None;
        }
        let r = a.try_readonly().ok()?;
        Some(r.as_array().iter().copied().collect())
    }
    if let Ok(a) = v.cast::<PyArray1<f64>>() {
        return read(a).map(Value::Floats);
    }
    if let Ok(a) = v.cast::<PyArray1<u32>>() {
        return read(a).map(Value::Indices);
    }
    None
}

/// The tree of one Python object.
pub fn value(v: &Bound<'_, PyAny>) -> Value {
    tree(v, 0)
}

fn tree(v: &Bound<'_, PyAny>, depth: usize) -> Value {
    if v.is_none() {
        return Value::Null;
    }
    if depth > MAX_DEPTH {
        return Value::Other {
            type_name: String::from("a value"),
            text: format!("nested more than {MAX_DEPTH} levels deep"),
        };
    }
    if v.is_instance_of::<PyBool>() {
        return Value::Bool(v.is_truthy().unwrap_or(false));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Value::Int(i),
            Err(_) => Value::BigInt(v.str().map(|s| s.to_string()).unwrap_or_default()),
        };
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Value::Float(f.value());
    }
    if let Ok(s) = v.cast::<PyString>() {
        return match s.to_str() {
            Ok(s) => Value::Str(s.to_owned()),
            Err(_) => other(v),
        };
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return table(d, depth, None);
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = match v.try_iter() {
            Ok(it) => it
                .map(|x| x.map(|x| tree(&x, depth + 1)))
                .collect::<PyResult<Vec<_>>>(),
            Err(e) => Err(e),
        };
        return items.map(Value::List).unwrap_or_else(|_| other(v));
    }
    if let Ok(arr) = v.cast::<PyUntypedArray>() {
        if arr.ndim() == 1
            && let Some(col) = column(v)
        {
            return col;
        }
        if arr.ndim() == 2
            && let Ok(rows) = v.try_iter()
        {
            let rows: PyResult<Vec<Value>> = rows.map(|r| r.map(|r| tree(&r, depth + 1))).collect();
            if let Ok(rows) = rows {
                return Value::List(rows);
            }
        }
        return match v.call_method0("tolist") {
            Ok(list) => tree(&list, depth),
            Err(_) => other(v),
        };
    }
    // numpy scalars (np.int64, np.bool_, np.float32): the Python value they stand for.
    if let Ok(item) = v.call_method0("item")
        && !item.is(v)
        && (item.is_instance_of::<PyInt>()
            || item.is_instance_of::<PyFloat>()
            || item.is_instance_of::<PyBool>())
    {
        return tree(&item, depth);
    }
    other(v)
}

/// The tree of the dict `d`, as [`value`] makes it, but for the entry `given.0`, whose
/// tree is `given.1` (the followers grouped into a table: `crate::followers`).
pub fn table_with(d: &Bound<'_, PyDict>, given: (&str, Value)) -> Value {
    table(d, 0, Some(given))
}

fn table(d: &Bound<'_, PyDict>, depth: usize, mut given: Option<(&str, Value)>) -> Value {
    let mut entries = Vec::with_capacity(d.len());
    for (k, x) in d.iter() {
        let Ok(key) = k.cast::<PyString>() else {
            return Value::Other {
                type_name: String::from("a table"),
                text: format!("with a key that is not a string: {}", short_repr(&k)),
            };
        };
        let key = key.to_string();
        let v = match given.take_if(|(name, _)| *name == key) {
            Some((_, v)) => v,
            None => tree(&x, depth + 1),
        };
        entries.push((key, v));
    }
    Value::Table(entries)
}

/// The Python object of a tree (the reverse of [`value`]), for the canonical form the
/// core writes (`schema::canonical`): tables are dicts (keys in their order), lists are
/// lists, float columns 1-D float64 numpy arrays, index columns 1-D uint32 numpy arrays,
/// and `Null`, bools, integers, floats and strings their Python values. An `Other`
/// (never written by the core) is refused.
pub fn to_python<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::BigInt(digits) => py.get_type::<PyInt>().call1((digits.as_str(),))?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::List(items) => {
            let out = PyList::empty(py);
            for x in items {
                out.append(to_python(py, x)?)?;
            }
            out.into_any()
        }
        Value::Table(entries) => {
            let out = PyDict::new(py);
            for (k, x) in entries {
                out.set_item(k, to_python(py, x)?)?;
            }
            out.into_any()
        }
        Value::Floats(c) => PyArray1::from_slice(py, c).into_any(),
        Value::Indices(c) => PyArray1::from_slice(py, c).into_any(),
        Value::Other { .. } => {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "cannot make a Python value of {}",
                v.describe()
            )));
        }
    })
}
