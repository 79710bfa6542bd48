//! Python objects <-> the core's scenario tree ([`Value`]): pure conversion, no checks.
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

use etsmc_core::sim::{Events, FollowerTable, ScenarioDesc, Value};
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
        let mut entries = Vec::with_capacity(d.len());
        for (k, x) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Value::Other {
                    type_name: String::from("a table"),
                    text: format!("with a key that is not a string: {}", short_repr(&k)),
                };
            };
            entries.push((key.to_string(), tree(&x, depth + 1)));
        }
        return Value::Table(entries);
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

/// The canonical form of a read scenario, for the typed Python classes: every default
/// written out, vectors as lists of m, triggers as `{rule, params, signal, mode,
/// min_interval, max_interval}`; a follower table and edge columns as numpy arrays
/// (`columns`: the edges were given as columns).
pub fn canonical<'py>(
    py: Python<'py>,
    d: &ScenarioDesc,
    edge_columns: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let sim = PyDict::new(py);
    sim.set_item("t_end", d.t_end)?;
    sim.set_item("dt", d.dt)?;
    sim.set_item("record_every", d.recording.every)?;
    let record = match (d.recording.trajectory, d.recording.events) {
        (true, _) => "full",
        (false, true) => "events",
        (false, false) => "summary",
    };
    sim.set_item("record", record)?;
    sim.set_item("settle_tol", d.settle_tol)?;
    if let Events::Located(p) = &d.events {
        sim.set_item("events", "located")?;
        sim.set_item("method", p.method.name())?;
        sim.set_item("rtol", p.rtol)?;
        sim.set_item("atol", p.atol)?;
        sim.set_item("event_tol", p.event_tol)?;
        sim.set_item("zeno_count", p.zeno_count)?;
        sim.set_item("zeno_tol", p.zeno_tol)?;
        sim.set_item("on_zeno", p.on_zeno.name())?;
        // Left out at its default (dt), so that it follows dt in sweeps.
        if p.zeno_dwell != d.dt {
            sim.set_item("zeno_dwell", p.zeno_dwell)?;
        }
    }
    out.set_item("simulation", sim)?;
    let defs = PyDict::new(py);
    for (k, v) in &d.definitions {
        defs.set_item(k, v)?;
    }
    out.set_item("definitions", defs)?;
    let graph = PyDict::new(py);
    if let Some(a) = &d.adjacency {
        let n = d.pinning.len();
        let rows: Vec<Vec<f64>> = a.chunks(n.max(1)).map(<[f64]>::to_vec).collect();
        graph.set_item("adjacency", rows)?;
    }
    if let Some(e) = &d.edges {
        if edge_columns {
            let cols = PyDict::new(py);
            let ends = |f: fn(&(usize, usize, f64)) -> usize| -> Vec<u32> {
                e.iter().map(|x| f(x) as u32).collect()
            };
            cols.set_item("i", PyArray1::from_vec(py, ends(|x| x.0)))?;
            cols.set_item("j", PyArray1::from_vec(py, ends(|x| x.1)))?;
            let w: Vec<f64> = e.iter().map(|x| x.2).collect();
            cols.set_item("w", PyArray1::from_vec(py, w))?;
            graph.set_item("edges", cols)?;
        } else {
            graph.set_item("edges", e.clone())?;
        }
    }
    if edge_columns || d.follower_table.is_some() {
        graph.set_item("pinning", PyArray1::from_slice(py, &d.pinning))?;
    } else {
        graph.set_item("pinning", d.pinning.clone())?;
    }
    out.set_item("graph", graph)?;
    let leader = PyDict::new(py);
    leader.set_item("dynamics", d.leader.dynamics.clone())?;
    leader.set_item("x0", d.leader.x0.clone())?;
    leader.set_item("disturbance", d.leader.disturbance.clone())?;
    out.set_item("leader", leader)?;
    match &d.follower_table {
        Some(t) => out.set_item("followers", table(py, t)?)?,
        None => {
            let list = PyList::empty(py);
            for f in &d.followers {
                let fd = PyDict::new(py);
                fd.set_item("dynamics", f.dynamics.clone())?;
                fd.set_item("x0", f.x0.clone())?;
                fd.set_item("offset", f.offset.clone())?;
                fd.set_item("disturbance", f.disturbance.clone())?;
                fd.set_item("trigger", trigger(py, f.trigger.as_ref())?)?;
                list.append(fd)?;
            }
            out.set_item("followers", list)?;
        }
    }
    let ctrl = PyDict::new(py);
    ctrl.set_item("law", &d.law)?;
    ctrl.set_item("K", d.k)?;
    ctrl.set_item("tau", d.tau)?;
    out.set_item("controller", ctrl)?;
    out.set_item("trigger", trigger(py, Some(&d.trigger))?)?;
    Ok(out)
}

fn table<'py>(py: Python<'py>, t: &FollowerTable) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let kinds = PyList::empty(py);
    for k in &t.kinds {
        let kd = PyDict::new(py);
        kd.set_item("dynamics", k.dynamics.clone())?;
        kd.set_item("disturbance", k.disturbance.clone())?;
        kd.set_item("trigger", trigger(py, k.trigger.as_ref())?)?;
        kinds.append(kd)?;
    }
    out.set_item("kinds", kinds)?;
    out.set_item("kind", PyArray1::from_slice(py, &t.kind))?;
    out.set_item("x0", PyArray1::from_slice(py, &t.x0))?;
    out.set_item("offset", PyArray1::from_slice(py, &t.offset))?;
    Ok(out)
}

fn trigger<'py>(
    py: Python<'py>,
    t: Option<&etsmc_core::sim::TriggerDesc>,
) -> PyResult<Bound<'py, PyAny>> {
    let Some(t) = t else {
        return Ok(py.None().into_bound(py));
    };
    let d = PyDict::new(py);
    d.set_item("rule", &t.rule)?;
    let params = PyDict::new(py);
    for (k, v) in &t.params {
        params.set_item(k, v)?;
    }
    d.set_item("params", params)?;
    d.set_item("signal", &t.signal)?;
    d.set_item("mode", t.mode.as_deref())?;
    d.set_item("min_interval", t.min_interval)?;
    d.set_item("max_interval", t.max_interval)?;
    Ok(d.into_any())
}
