//! A long list of followers read into the columns of a follower table
//! (docs/scenario.md, "The follower table (large swarms)"), so that it is read and built
//! as fast as the table: followers whose dynamics, disturbance and trigger are equal
//! share a kind ([`crate::grouping`]), and their initial states and offsets become two
//! float columns. Two lists are grouped: `Follower` objects ([`group_followers`], each
//! follower's fields as one tuple, its `_row`) and `[[followers]]` dicts
//! ([`group_dicts`], for `Scenario.from_dict` and files). No Python object is made per
//! follower, and nothing is checked here: a list that the columns cannot hold gives
//! `None`, and the scenario's reader then reads the list as it is and names what it
//! refuses.

use etsmc_core::sim::{Value, schema};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::grouping::{Compare, Kinds};
use crate::parts::TableArrays;

/// Lists of at least this many followers are read as the table of kinds they stand for
/// (README, "Large swarms"); shorter ones as they are.
pub const GROUP_MIN: usize = 256;

/// The kinds, each as the `(dynamics, disturbance, trigger)` of its first follower, and
/// the columns `kind` (uint32), `x0` and `offset` (float64, N m values row-major).
type Columns<'py> = (Bound<'py, PyList>, TableArrays<'py>);

/// The follower table of N followers given by their rows, each the tuple
/// `(dynamics, disturbance, trigger, x0, offset)` of one follower (fields compared as
/// Python compares them), or `None` when the columns cannot hold them (a field that
/// cannot be hashed among them; more kinds than [`crate::grouping::FOLLOWERS_PER_KIND`]
/// allows). Raises what comparing two fields raises.
#[pyfunction]
pub fn group_followers<'py>(
    py: Python<'py>,
    rows: &Bound<'py, PyList>,
) -> PyResult<Option<Columns<'py>>> {
    let n = rows.len();
    let row = |i: usize| -> PyResult<Option<Bound<'py, PyTuple>>> {
        let r = rows.get_item(i)?;
        Ok(r.cast_exact::<PyTuple>()
            .ok()
            .filter(|t| t.len() == 5)
            .cloned())
    };
    let Some(first) = (if n == 0 { None } else { row(0)? }) else {
        return Ok(None);
    };
    let Ok(m) = first.get_borrowed_item(3)?.len() else {
        return Ok(None);
    };
    let mut kinds = Kinds::new(py, Compare::Python, n);
    let mut columns = FloatColumns::new(n, m);
    for i in 0..n {
        let Some(r) = row(i)? else {
            return Ok(None);
        };
        let parts = [r.get_item(0)?, r.get_item(1)?, r.get_item(2)?];
        let Some(q) = kinds.of(parts)? else {
            return Ok(None);
        };
        columns.kind.push(q);
        if !floats(&*r.get_borrowed_item(3)?, m, &mut columns.x0)
            || !floats(&*r.get_borrowed_item(4)?, m, &mut columns.offset)
        {
            return Ok(None);
        }
    }
    let first = PyList::empty(py);
    for parts in kinds.first {
        first.append(PyTuple::new(py, parts)?)?;
    }
    Ok(Some((
        first,
        (
            PyArray1::from_vec(py, columns.kind),
            PyArray1::from_vec(py, columns.x0),
            PyArray1::from_vec(py, columns.offset),
        ),
    )))
}

/// The columns of a grouped list, N values or N m values row-major.
struct FloatColumns {
    kind: Vec<u32>,
    x0: Vec<f64>,
    offset: Vec<f64>,
}

impl FloatColumns {
    fn new(n: usize, m: usize) -> Self {
        FloatColumns {
            kind: Vec::with_capacity(n),
            x0: Vec::with_capacity(n * m),
            offset: Vec::with_capacity(n * m),
        }
    }
}

/// Appends a tuple of `m` floats; false for anything else.
fn floats(v: &Bound<'_, PyAny>, m: usize, out: &mut Vec<f64>) -> bool {
    let Ok(t) = v.cast_exact::<PyTuple>() else {
        return false;
    };
    if t.len() != m {
        return false;
    }
    for c in 0..m {
        match t
            .get_borrowed_item(c)
            .map(|x| x.cast_exact::<PyFloat>().map(|x| x.value()))
        {
            Ok(Ok(x)) => out.push(x),
            _ => return false,
        }
    }
    true
}

/// The follower table, marked [`schema::AS_LIST`], of a list of N >= [`GROUP_MIN`]
/// `[[followers]]` dicts, or `None` when the table cannot hold them: an entry that is
/// not a dict, a key that is not one of [`schema::FOLLOWER_KEYS`], a missing `dynamics`
/// or `x0`, an `x0` or `offset` that is not a number or a list of numbers (integers or
/// floats) of the first follower's length m (a number stands for every component of
/// an offset), or more kinds than [`crate::grouping::FOLLOWERS_PER_KIND`] allows. The
/// kinds hold each follower's `dynamics`, `disturbance` and `trigger` as given (a
/// missing or `None` one left out, so the reader takes its default) and are compared as
/// trees; a missing offset is [`schema::DEFAULT_OFFSET`].
pub fn group_dicts<'py>(py: Python<'py>, list: &Bound<'py, PyList>) -> PyResult<Option<Value>> {
    let n = list.len();
    if n < GROUP_MIN {
        return Ok(None);
    }
    let keys: Vec<_> = (schema::FOLLOWER_KEYS.iter())
        .map(|k| PyString::intern(py, k))
        .collect();
    let slot = |name: &str| schema::FOLLOWER_KEYS.iter().position(|k| *k == name);
    let (Some(dynamics), Some(x0), Some(offset)) = (slot("dynamics"), slot("x0"), slot("offset"))
    else {
        return Ok(None);
    };
    // The kind's keys, as the follower's keys are numbered.
    let kind_keys: [Option<usize>; 3] =
        std::array::from_fn(|f| schema::KIND_KEYS.get(f).and_then(|k| slot(k)));
    let mut kinds = Kinds::new(py, Compare::Tree, n);
    let mut m = None;
    let mut columns = FloatColumns::new(n, 1);
    let none = py.None().into_bound(py);
    for item in list.iter() {
        let Ok(d) = item.cast::<PyDict>() else {
            return Ok(None);
        };
        let mut fields: [Option<Bound<'py, PyAny>>; schema::FOLLOWER_KEYS.len()] =
            Default::default();
        for (k, v) in d.iter() {
            let at = match keys.iter().position(|key| key.as_ptr() == k.as_ptr()) {
                Some(at) => Some(at),
                None => k
                    .cast::<PyString>()
                    .ok()
                    .and_then(|k| slot(k.to_str().ok()?)),
            };
            let Some(at) = at else {
                return Ok(None);
            };
            fields[at] = Some(v).filter(|v| !v.is_none());
        }
        let parts = kind_keys.map(|k| {
            k.and_then(|k| fields[k].clone())
                .unwrap_or_else(|| none.clone())
        });
        if fields[dynamics].is_none() {
            return Ok(None);
        }
        let Some(q) = kinds.of(parts)? else {
            return Ok(None);
        };
        columns.kind.push(q);
        let Some(x) = &fields[x0] else {
            return Ok(None);
        };
        let got = numbers(x, &mut columns.x0);
        let Some(dim) = *m.get_or_insert(got) else {
            return Ok(None);
        };
        if got != Some(dim) {
            return Ok(None);
        }
        match &fields[offset] {
            None => (columns.offset).extend(std::iter::repeat_n(schema::DEFAULT_OFFSET, dim)),
            Some(v) => match numbers(v, &mut columns.offset) {
                // A number stands for every component.
                Some(1) if v.cast::<PyFloat>().is_ok() || v.cast_exact::<PyInt>().is_ok() => {
                    let x = columns.offset[columns.offset.len() - 1];
                    (columns.offset).extend(std::iter::repeat_n(x, dim - 1));
                }
                Some(got) if got == dim => {}
                _ => return Ok(None),
            },
        }
    }
    let kind_table = |q: usize| {
        let entries = (schema::KIND_KEYS.iter())
            .zip(kinds.trees(q))
            .filter(|(_, v)| **v != Value::Null)
            .map(|(k, v)| (*k, v.clone()));
        Value::table(entries)
    };
    Ok(Some(Value::table([
        (
            "kinds",
            Value::List((0..kinds.first.len()).map(kind_table).collect()),
        ),
        ("kind", Value::Indices(columns.kind)),
        ("x0", Value::Floats(columns.x0)),
        ("offset", Value::Floats(columns.offset)),
        (schema::AS_LIST, Value::Bool(true)),
    ])))
}

/// Appends the numbers of `v`, a number or a list (or tuple) of numbers, as the reader
/// reads them (an integer as its float, no bool): how many, or `None` for anything else
/// (an empty list included).
fn numbers(v: &Bound<'_, PyAny>, out: &mut Vec<f64>) -> Option<usize> {
    fn one(x: &Bound<'_, PyAny>) -> Option<f64> {
        if let Ok(f) = x.cast::<PyFloat>() {
            return Some(f.value());
        }
        let i = x.cast_exact::<PyInt>().ok()?;
        i.extract::<i64>().ok().map(|i| i as f64)
    }
    fn all<'py>(
        items: impl Iterator<Item = Bound<'py, PyAny>>,
        out: &mut Vec<f64>,
    ) -> Option<usize> {
        let mut len = 0;
        for x in items {
            out.push(one(&x)?);
            len += 1;
        }
        Some(len).filter(|&len| len > 0)
    }
    if let Some(x) = one(v) {
        out.push(x);
        return Some(1);
    }
    if let Ok(l) = v.cast_exact::<PyList>() {
        return all(l.iter(), out);
    }
    all(v.cast_exact::<PyTuple>().ok()?.iter(), out)
}
