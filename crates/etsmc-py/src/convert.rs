//! Python scenario dict -> [`ScenarioDesc`]: pure conversion, no defaults, no checks of
//! values (the core validates those). Every error is a [`SimError::Config`] that names
//! the key, in the core's path style (`simulation.dt`, `followers[2].x0`,
//! `trigger.rule`, `graph.edges[3]`).
//!
//! Rules:
//! * every key listed in the dict format is required, except those whose value may be
//!   `None` (`mode`, a follower's `trigger`, `graph.adjacency`, `graph.edges`), which may
//!   also be absent; unknown keys are errors;
//! * numbers: `int` or `float` (numpy scalars too), never `bool`; integers (`m`,
//!   `record_every`, edge ends) must be integral;
//! * lists: any sequence except `str` (lists, tuples, numpy arrays); `adjacency` is a
//!   list of rows or a 2-D numpy array, N x N;
//! * `followers` is a list of follower dicts or, for large swarms, the table
//!   `{kinds, kind, x0, offset}` (kinds: dicts of `dynamics, disturbance, trigger`; `x0`
//!   and `offset` flattened row-major); `graph.edges` a list of `[i, j, a_ij]` or the
//!   columns `{i, j, w}`. Columns given as 1-D numpy arrays of float64 (values) or uint32
//!   (kinds, edge ends) are read without a Python object per value.

use std::string::String;
use std::vec::Vec;

use etsmc_core::sim::{
    AgentDesc, FollowerKind, FollowerTable, Recording, ScenarioDesc, SimError, TriggerDesc,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

type Conv<T> = Result<T, SimError>;

const TOP_KEYS: &[&str] = &[
    "m",
    "t_end",
    "dt",
    "record_every",
    "record",
    "settle_tol",
    "definitions",
    "leader",
    "followers",
    "graph",
    "controller",
    "trigger",
];
/// Top-level keys that live in the `[simulation]` table of a scenario file.
const SIMULATION_KEYS: &[&str] = &["t_end", "dt", "record_every", "record", "settle_tol"];
const LEADER_KEYS: &[&str] = &["dynamics", "x0", "disturbance"];
const FOLLOWER_KEYS: &[&str] = &["dynamics", "x0", "offset", "disturbance", "trigger"];
const TABLE_KEYS: &[&str] = &["kinds", "kind", "x0", "offset"];
const KIND_KEYS: &[&str] = &["dynamics", "disturbance", "trigger"];
const EDGE_COLUMNS: &[&str] = &["i", "j", "w"];
const GRAPH_KEYS: &[&str] = &["adjacency", "edges", "pinning"];
const CONTROLLER_KEYS: &[&str] = &["law", "K", "tau"];
const TRIGGER_KEYS: &[&str] = &[
    "rule",
    "params",
    "signal",
    "mode",
    "min_interval",
    "max_interval",
];

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| String::from("?"))
}

fn wrong(field: &str, expected: &str, v: &Bound<'_, PyAny>) -> SimError {
    SimError::config(
        field,
        format!(
            "expected {expected}, got {} {}",
            type_name(v),
            short_repr(v)
        ),
    )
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

fn as_f64(field: &str, v: &Bound<'_, PyAny>) -> Conv<f64> {
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() {
        return Err(wrong(field, "a number", v));
    }
    v.extract::<f64>().map_err(|_| wrong(field, "a number", v))
}

fn as_usize(field: &str, v: &Bound<'_, PyAny>) -> Conv<usize> {
    if v.is_instance_of::<PyBool>() {
        return Err(wrong(field, "a non-negative integer", v));
    }
    if let Ok(i) = v.extract::<usize>() {
        return Ok(i);
    }
    // Integral floats (e.g. an edge list given as a float numpy array).
    if let Ok(x) = v.extract::<f64>()
        && x.fract() == 0.0
        && x >= 0.0
        && x < 2f64.powi(53)
    {
        return Ok(x as usize);
    }
    Err(wrong(field, "a non-negative integer", v))
}

fn as_string(field: &str, v: &Bound<'_, PyAny>) -> Conv<String> {
    v.cast::<PyString>()
        .map(|s| s.to_string())
        .map_err(|_| wrong(field, "a string", v))
}

/// The items of a sequence (not a `str`, not a mapping).
fn items<'py>(field: &str, v: &Bound<'py, PyAny>) -> Conv<Vec<Bound<'py, PyAny>>> {
    if v.is_instance_of::<PyString>() || v.is_instance_of::<PyDict>() {
        return Err(wrong(field, "a list", v));
    }
    let iter = v.try_iter().map_err(|_| wrong(field, "a list", v))?;
    iter.collect::<PyResult<Vec<_>>>()
        .map_err(|e| SimError::config(field, format!("cannot read the list: {e}")))
}

fn f64s(field: &str, v: &Bound<'_, PyAny>) -> Conv<Vec<f64>> {
    items(field, v)?
        .iter()
        .enumerate()
        .map(|(k, x)| as_f64(&format!("{field}[{k}]"), x))
        .collect()
}

/// A 1-D numpy array of `T`, aligned (rust-numpy requires it), read without a Python
/// object per value; `None` for anything else.
fn numpy_column<T: numpy::Element + Copy>(
    field: &str,
    v: &Bound<'_, PyAny>,
) -> Conv<Option<Vec<T>>> {
    let Ok(a) = v.cast::<PyArray1<T>>() else {
        return Ok(None);
    };
    if !(a.data() as usize).is_multiple_of(core::mem::align_of::<T>()) {
        return Ok(None);
    }
    let a = a
        .try_readonly()
        .map_err(|e| SimError::config(field, e.to_string()))?;
    Ok(Some(a.as_array().iter().copied().collect()))
}

/// A float64 column: a 1-D numpy array or any sequence; `name(k)` is the field of entry k.
fn f64_column(field: &str, v: &Bound<'_, PyAny>, name: impl Fn(usize) -> String) -> Conv<Vec<f64>> {
    if let Some(col) = numpy_column::<f64>(field, v)? {
        return Ok(col);
    }
    items(field, v)?
        .iter()
        .enumerate()
        .map(|(k, x)| as_f64(&name(k), x))
        .collect()
}

/// A column of integers in 0..2^32: a 1-D uint32 numpy array or any sequence; `name(k)`
/// is the field of entry k.
fn u32_column(field: &str, v: &Bound<'_, PyAny>, name: impl Fn(usize) -> String) -> Conv<Vec<u32>> {
    if let Some(col) = numpy_column::<u32>(field, v)? {
        return Ok(col);
    }
    items(field, v)?
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let f = name(k);
            let i = as_usize(&f, x)?;
            u32::try_from(i).map_err(|_| wrong(&f, "an integer below 2^32", x))
        })
        .collect()
}

fn strings(field: &str, v: &Bound<'_, PyAny>) -> Conv<Vec<String>> {
    items(field, v)?
        .iter()
        .enumerate()
        .map(|(k, x)| as_string(&format!("{field}[{k}]"), x))
        .collect()
}

/// One dict of the format, with its path; unknown keys are refused on creation.
struct Table<'py> {
    dict: Bound<'py, PyDict>,
    path: String,
}

impl<'py> Table<'py> {
    fn new(path: String, v: &Bound<'py, PyAny>, allowed: &[&str]) -> Conv<Self> {
        let name = if path.is_empty() { "scenario" } else { &path };
        let dict = v
            .cast::<PyDict>()
            .map_err(|_| wrong(name, "a dict", v))?
            .clone();
        for key in dict.keys() {
            let k = key
                .cast::<PyString>()
                .map_err(|_| wrong(name, "string keys", &key))?
                .to_string();
            if !allowed.contains(&k.as_str()) {
                return Err(SimError::config(
                    join(&path, &k),
                    format!("unknown key {k:?} in {name}; expected one of {allowed:?}"),
                ));
            }
        }
        Ok(Table { dict, path })
    }

    fn field(&self, key: &str) -> String {
        if self.path.is_empty() && SIMULATION_KEYS.contains(&key) {
            format!("simulation.{key}")
        } else {
            join(&self.path, key)
        }
    }

    /// The value of `key`, `None` when absent or `None`.
    fn opt(&self, key: &str) -> Conv<Option<Bound<'py, PyAny>>> {
        let v = self
            .dict
            .get_item(key)
            .map_err(|e| SimError::config(self.field(key), e.to_string()))?;
        Ok(v.filter(|v| !v.is_none()))
    }

    fn req(&self, key: &str) -> Conv<Bound<'py, PyAny>> {
        self.opt(key)?
            .ok_or_else(|| SimError::config(self.field(key), format!("missing key {key:?}")))
    }

    fn f64(&self, key: &str) -> Conv<f64> {
        as_f64(&self.field(key), &self.req(key)?)
    }

    fn usize(&self, key: &str) -> Conv<usize> {
        as_usize(&self.field(key), &self.req(key)?)
    }

    fn string(&self, key: &str) -> Conv<String> {
        as_string(&self.field(key), &self.req(key)?)
    }

    fn f64s(&self, key: &str) -> Conv<Vec<f64>> {
        f64s(&self.field(key), &self.req(key)?)
    }

    /// A column whose entry k is named `name(k)` in errors.
    fn f64_column(&self, key: &str, name: impl Fn(usize) -> String) -> Conv<Vec<f64>> {
        f64_column(&self.field(key), &self.req(key)?, name)
    }

    fn u32_column(&self, key: &str, name: impl Fn(usize) -> String) -> Conv<Vec<u32>> {
        u32_column(&self.field(key), &self.req(key)?, name)
    }

    fn strings(&self, key: &str) -> Conv<Vec<String>> {
        strings(&self.field(key), &self.req(key)?)
    }

    fn table(&self, key: &str, allowed: &[&str]) -> Conv<Table<'py>> {
        Table::new(self.field(key), &self.req(key)?, allowed)
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        String::from(key)
    } else {
        format!("{path}.{key}")
    }
}

/// Converts the scenario dict of `_etsmc.simulate` / `_etsmc.check`.
pub fn scenario_desc(v: &Bound<'_, PyAny>) -> Conv<ScenarioDesc> {
    let top = Table::new(String::new(), v, TOP_KEYS)?;
    let m = top.usize("m")?;
    let record = top.string("record")?;
    let (trajectory, events) = match record.as_str() {
        "full" => (true, true),
        "events" => (false, true),
        "summary" => (false, false),
        other => {
            return Err(SimError::config(
                "simulation.record",
                format!("unknown record {other:?}; expected \"full\", \"events\" or \"summary\""),
            ));
        }
    };
    let recording = Recording {
        every: top.usize("record_every")?,
        trajectory,
        events,
    };
    let definitions = definitions(&top.req("definitions")?)?;
    let leader = {
        let t = top.table("leader", LEADER_KEYS)?;
        AgentDesc {
            dynamics: t.strings("dynamics")?,
            x0: t.f64s("x0")?,
            offset: vec![0.0; m],
            disturbance: t.strings("disturbance")?,
            trigger: None,
        }
    };
    let (followers, follower_table) = followers(&top.req("followers")?)?;
    let graph = top.table("graph", GRAPH_KEYS)?;
    let adjacency = match graph.opt("adjacency")? {
        Some(a) => Some(adjacency(&a)?),
        None => None,
    };
    let edges = match graph.opt("edges")? {
        Some(e) => Some(edges(&e)?),
        None => None,
    };
    let controller = top.table("controller", CONTROLLER_KEYS)?;
    Ok(ScenarioDesc {
        m,
        t_end: top.f64("t_end")?,
        dt: top.f64("dt")?,
        recording,
        settle_tol: top.f64("settle_tol")?,
        definitions,
        leader,
        followers,
        follower_table,
        adjacency,
        edges,
        pinning: graph.f64_column("pinning", |k| format!("graph.pinning[{k}]"))?,
        law: controller.string("law")?,
        k: controller.f64("K")?,
        tau: controller.f64("tau")?,
        trigger: trigger(String::from("trigger"), &top.req("trigger")?)?,
    })
}

/// A list of follower dicts, or the table form `{kinds, kind, x0, offset}` (`x0` and
/// `offset` flattened row-major, N m values each).
fn followers(v: &Bound<'_, PyAny>) -> Conv<(Vec<AgentDesc>, Option<FollowerTable>)> {
    if v.is_instance_of::<PyDict>() {
        let t = Table::new(String::from("followers"), v, TABLE_KEYS)?;
        let mut kinds = Vec::new();
        for (q, k) in items(&t.field("kinds"), &t.req("kinds")?)?
            .iter()
            .enumerate()
        {
            let k = Table::new(format!("followers.kinds[{q}]"), k, KIND_KEYS)?;
            kinds.push(FollowerKind {
                dynamics: k.strings("dynamics")?,
                disturbance: k.strings("disturbance")?,
                trigger: match k.opt("trigger")? {
                    Some(v) => Some(trigger(k.field("trigger"), &v)?),
                    None => None,
                },
            });
        }
        // Entries are named per follower (1-based), as the core names them; `x0` and
        // `offset` are flat, so their entry k is value k of the N m.
        let flat = |name: &'static str| move |k: usize| format!("followers.{name}[{k}]");
        let table = FollowerTable {
            kinds,
            kind: t.u32_column("kind", |k| format!("followers[{}].kind", k + 1))?,
            x0: t.f64_column("x0", flat("x0"))?,
            offset: t.f64_column("offset", flat("offset"))?,
        };
        return Ok((Vec::new(), Some(table)));
    }
    let mut out = Vec::new();
    for (k, f) in items("followers", v)?.iter().enumerate() {
        let t = Table::new(format!("followers[{}]", k + 1), f, FOLLOWER_KEYS)?;
        out.push(AgentDesc {
            dynamics: t.strings("dynamics")?,
            x0: t.f64s("x0")?,
            offset: t.f64s("offset")?,
            disturbance: t.strings("disturbance")?,
            trigger: match t.opt("trigger")? {
                Some(v) => Some(trigger(t.field("trigger"), &v)?),
                None => None,
            },
        });
    }
    Ok((out, None))
}

fn definitions(v: &Bound<'_, PyAny>) -> Conv<Vec<(String, String)>> {
    let mut out = Vec::new();
    for (k, pair) in items("definitions", v)?.iter().enumerate() {
        let field = format!("definitions[{k}]");
        let p = items(&field, pair)?;
        let [name, src] = p.as_slice() else {
            return Err(wrong(&field, "a [name, expression] pair", pair));
        };
        let name = as_string(&field, name)?;
        let src = as_string(&format!("definitions.{name}"), src)?;
        out.push((name, src));
    }
    Ok(out)
}

fn trigger(path: String, v: &Bound<'_, PyAny>) -> Conv<TriggerDesc> {
    let t = Table::new(path, v, TRIGGER_KEYS)?;
    let params_field = t.field("params");
    let params = t.req("params")?;
    let params = params
        .cast::<PyDict>()
        .map_err(|_| wrong(&params_field, "a dict of numbers", &params))?;
    let mut named = Vec::with_capacity(params.len());
    for (name, value) in params.iter() {
        let name = as_string(&params_field, &name)?;
        // Parameters are named as in a scenario file: `trigger.c0`, not `trigger.params.c0`.
        named.push((name.clone(), as_f64(&t.field(&name), &value)?));
    }
    Ok(TriggerDesc {
        rule: t.string("rule")?,
        params: named,
        signal: t.string("signal")?,
        mode: match t.opt("mode")? {
            Some(m) => Some(as_string(&t.field("mode"), &m)?),
            None => None,
        },
        min_interval: t.f64("min_interval")?,
        max_interval: t.f64("max_interval")?,
    })
}

/// Row-major N x N from a list of rows or a 2-D numpy array.
fn adjacency(v: &Bound<'_, PyAny>) -> Conv<Vec<f64>> {
    const FIELD: &str = "graph.adjacency";
    if let Ok(arr) = v.cast::<PyUntypedArray>() {
        if arr.ndim() != 2 {
            return Err(SimError::config(
                FIELD,
                format!("expected a 2-D array, got {} dimensions", arr.ndim()),
            ));
        }
        if let Ok(a) = arr.cast::<PyArray2<f64>>() {
            let a = a
                .try_readonly()
                .map_err(|e| SimError::config(FIELD, e.to_string()))?;
            return Ok(a.as_array().iter().copied().collect());
        }
        // Other dtypes (ints, bools) go through the generic sequence path below.
    }
    let rows = items(FIELD, v)?;
    let n = rows.len();
    let mut out = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        let field = format!("{FIELD}[{i}]");
        let r = f64s(&field, row)?;
        if r.len() != n {
            return Err(SimError::config(
                field,
                format!("every row needs {n} entries (N x N), got {}", r.len()),
            ));
        }
        out.extend(r);
    }
    Ok(out)
}

/// `[[i, j, w], ...]`, 1-based follower numbers; or the columns `{i, j, w}` (numpy
/// arrays: uint32 ends, float64 weights, read without a Python object per value).
fn edges(v: &Bound<'_, PyAny>) -> Conv<Vec<(usize, usize, f64)>> {
    if v.is_instance_of::<PyDict>() {
        let t = Table::new(String::from("graph.edges"), v, EDGE_COLUMNS)?;
        let entry = |k: usize| format!("graph.edges[{k}]");
        let (i, j, w) = (
            t.u32_column("i", entry)?,
            t.u32_column("j", entry)?,
            t.f64_column("w", entry)?,
        );
        if i.len() != j.len() || i.len() != w.len() {
            return Err(SimError::config(
                "graph.edges",
                format!(
                    "the columns i, j, w need equal lengths, got {}, {}, {}",
                    i.len(),
                    j.len(),
                    w.len()
                ),
            ));
        }
        let zipped = i.iter().zip(&j).zip(&w);
        return Ok(zipped
            .map(|((&i, &j), &w)| (i as usize, j as usize, w))
            .collect());
    }
    let mut out = Vec::new();
    for (k, e) in items("graph.edges", v)?.iter().enumerate() {
        let field = format!("graph.edges[{k}]");
        let p = items(&field, e)?;
        let [i, j, w] = p.as_slice() else {
            return Err(wrong(&field, "an [i, j, a_ij] triple", e));
        };
        out.push((
            as_usize(&field, i)?,
            as_usize(&field, j)?,
            as_f64(&field, w)?,
        ));
    }
    Ok(out)
}
