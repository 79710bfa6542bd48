//! `Spec`: one scenario read and validated once by the core and kept, built, for runs;
//! overrides are applied to the scenario's tree in the core ([`tree_with`]).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use etsmc_core::sim::schema::{Overridden, OverrideNames};
use etsmc_core::sim::{FieldPath, Scenario, ScenarioDesc, SimError, Value, schema};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{table_with, to_python, value};
use crate::errors::{Error, EtsmcError, guard, panic_error};
use crate::followers::group_dicts;

/// A scenario read and built by the core (`Spec(dict)`); raises `ConfigError` (and its
/// subclasses) for anything that would stop a run, except a graph with unreachable
/// followers, which [`crate::sim::check`] reports and a run refuses. It keeps the built
/// scenario only, not the tree it was read from: the Python scenario keeps the dict it
/// was made from, and overrides read it again ([`Spec::read`]).
#[pyclass(name = "Spec", frozen, module = "etsmc._etsmc")]
pub struct Spec {
    built: Result<Arc<Scenario>, SimError>,
    /// State dimension.
    #[pyo3(get)]
    m: usize,
    /// Number of followers.
    #[pyo3(get)]
    n: usize,
    /// Number of steps.
    #[pyo3(get)]
    steps: usize,
}

impl Spec {
    /// `desc` built; its errors named by `names` (those of the overrides it was read
    /// with).
    fn from_desc(py: Python<'_>, desc: ScenarioDesc, names: &OverrideNames) -> PyResult<Spec> {
        let (m, n) = (desc.m, desc.n());
        let steps_given = ((desc.t_end / desc.dt).round() as usize).max(1);
        let built = match build_interruptible(py, desc)? {
            Ok(sc) => Ok(Arc::new(sc)),
            Err(e @ SimError::Unreachable { .. }) => Err(e),
            Err(e) => return Err(Error::from(names.name(e)).into()),
        };
        let steps = built.as_ref().map_or(steps_given, |sc| sc.steps());
        crate::heap::release_after_build(n);
        Ok(Spec { built, m, n, steps })
    }

    /// The built scenario, or the error that keeps it from running.
    pub fn scenario(&self) -> Result<Arc<Scenario>, Error> {
        self.built.clone().map_err(Error::from)
    }
}

/// The tree of `data` with `overrides` (an iterable of `(key, value)`, or None) applied.
pub fn tree_with(
    data: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
) -> Result<Overridden, Error> {
    let mut tree = Overridden::new(value(data));
    if let Some(items) = overrides {
        for (path, v) in self::overrides(items)? {
            tree.apply(&path, v)?;
        }
    }
    Ok(tree)
}

/// The canonical form of `desc`, read from `tree`, as Python (its edges as columns when
/// the tree gave them so).
fn canonical<'py>(
    py: Python<'py>,
    desc: &ScenarioDesc,
    tree: &Value,
) -> PyResult<Bound<'py, PyDict>> {
    let columns = matches!(
        tree.get("graph").and_then(|g| g.get("edges")),
        Some(Value::Table(_))
    );
    Ok(to_python(py, &schema::canonical(desc, columns))?.cast_into::<PyDict>()?)
}

/// The tree of the scenario dict `data` with its followers grouped into a table, when
/// they are a long list of `[[followers]]` dicts that a table holds ([`group_dicts`]).
fn grouped(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Option<Value>> {
    let Ok(d) = data.cast::<PyDict>() else {
        return Ok(None);
    };
    let Some(followers) = d.get_item("followers")? else {
        return Ok(None);
    };
    let Ok(list) = followers.cast::<PyList>() else {
        return Ok(None);
    };
    Ok(group_dicts(py, list)?.map(|table| table_with(d, ("followers", table))))
}

/// `tree` read and built, with its canonical form and itself as Python ([`Spec::load`]).
fn loaded<'py>(
    py: Python<'py>,
    tree: Value,
) -> PyResult<(Spec, Bound<'py, PyDict>, Bound<'py, PyAny>)> {
    guard(|| {
        let tree = Overridden::new(tree);
        let desc = tree.read().map_err(Error::from)?;
        let c = canonical(py, &desc, &tree.tree)?;
        let spec = Spec::from_desc(py, desc, &tree.names)?;
        Ok((spec, c, to_python(py, &tree.into_source())?))
    })
}

/// Wall time between two checks for signals (Ctrl-C) while a scenario is built.
const SIGNAL_INTERVAL: Duration = Duration::from_millis(50);

/// Builds `desc` (compiles its expressions, checks its graph) on a thread of its own
/// while this one checks for signals: Ctrl-C raises at once, and the build, which cannot
/// stop half-way, finishes on its own and is dropped (its time is bounded by the
/// expressions' size limits).
fn build_interruptible(py: Python<'_>, desc: ScenarioDesc) -> PyResult<Result<Scenario, SimError>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(catch_unwind(AssertUnwindSafe(|| desc.build())));
    });
    py.detach(move || {
        loop {
            match rx.recv_timeout(SIGNAL_INTERVAL) {
                Ok(Ok(built)) => return Ok(built),
                Ok(Err(payload)) => return Err(panic_error(payload)),
                Err(RecvTimeoutError::Timeout) => Python::attach(|py| py.check_signals())?,
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(panic_error(Box::new(
                        "the build thread ended without a result",
                    )));
                }
            }
        }
    })
}

/// `(path, value)` pairs from Python: the path as text (`controller.K`,
/// `followers[2].x0`), the value any object.
pub fn overrides(items: &Bound<'_, PyAny>) -> Result<Vec<(FieldPath, Value)>, Error> {
    let mut out = Vec::new();
    let iter = items
        .try_iter()
        .map_err(|_| SimError::config("overrides", "expected (key, value) pairs"))?;
    for item in iter {
        let item = item.map_err(|e| SimError::config("overrides", e.to_string()))?;
        let (key, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item
            .extract()
            .map_err(|_| SimError::config("overrides", "expected (key, value) pairs"))?;
        let text: String = key.extract().map_err(|_| {
            let shown = key
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| String::from("?"));
            SimError::config(
                "overrides",
                format!("a key must be a string of UTF-8 text, got {shown}"),
            )
        })?;
        let path = FieldPath::parse(&text).ok_or_else(|| {
            SimError::config(
                text.as_str(),
                format!("cannot override {text:?}: not a key path such as controller.K or followers[2].x0"),
            )
        })?;
        out.push((path, value(&v)));
    }
    Ok(out)
}

#[pymethods]
impl Spec {
    #[new]
    #[pyo3(signature = (data, /))]
    fn new(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Self> {
        guard(|| {
            // Through `Overridden`, with no override: a follower table marked
            // `schema::AS_LIST` is read as the other readers read it.
            let tree = tree_with(data, None)?;
            let desc = tree.read().map_err(Error::from)?;
            // The tree's columns are copied into `desc`: free them before the build.
            let Overridden { tree, names } = tree;
            drop(tree);
            Spec::from_desc(py, desc, &names)
        })
    }

    /// `data` with `overrides` (an iterable of `(key, value)`, or None) applied, read and
    /// built: `(spec, canonical)`, the canonical form as the core writes it
    /// (`schema::canonical`: every default written out) for the typed Python classes.
    #[staticmethod]
    #[pyo3(signature = (data, overrides=None, /))]
    fn read<'py>(
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
        overrides: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Spec, Bound<'py, PyDict>)> {
        guard(|| {
            let Overridden { tree, names } = tree_with(data, overrides)?;
            let desc = schema::read(&tree)
                .map_err(|e| names.name(e))
                .map_err(Error::from)?;
            let c = canonical(py, &desc, &tree)?;
            drop(tree);
            Ok((Spec::from_desc(py, desc, &names)?, c))
        })
    }

    /// `data`, a scenario dict, read and built as [`Spec::read`] reads it with no
    /// override, but a long list of `[[followers]]` dicts is read as the follower table
    /// it stands for ([`group_dicts`]; when the table is refused, the list is read as it
    /// is, so that the error names the follower as the list does): `(spec, canonical,
    /// source)`, `source` the tree that was read made anew in Python (dicts, lists, new
    /// numpy arrays; the grouped table marked `schema::AS_LIST`), which the scenario
    /// keeps to read again with overrides instead of the caller's dict.
    #[staticmethod]
    #[pyo3(signature = (data, /))]
    fn load<'py>(
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
    ) -> PyResult<(Spec, Bound<'py, PyDict>, Bound<'py, PyAny>)> {
        if let Some(tree) = guard(|| grouped(py, data))? {
            match loaded(py, tree) {
                Err(e) if e.is_instance_of::<EtsmcError>(py) => {}
                done => return done,
            }
        }
        loaded(py, value(data))
    }

    /// True when some follower's (or kind's) own trigger in `data` has no `rule`: it
    /// takes the keys it does not set from the scenario's trigger, so a `trigger.*`
    /// override changes it.
    #[staticmethod]
    #[pyo3(signature = (data, overrides=None, /))]
    fn follows_trigger(
        data: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let tree = guard(|| Ok(tree_with(data, overrides)?.tree))?;
        let partial = |v: &Value| {
            v.get("trigger")
                .is_some_and(|t| matches!(t, Value::Table(_)) && t.get("rule").is_none())
        };
        Ok(match tree.get("followers") {
            Some(Value::List(items)) => items.iter().any(partial),
            Some(table @ Value::Table(_)) => {
                matches!(table.get("kinds"), Some(Value::List(kinds)) if kinds.iter().any(partial))
            }
            _ => false,
        })
    }

    fn __repr__(&self) -> String {
        format!("Spec(m={}, n={}, steps={})", self.m, self.n, self.steps)
    }
}
