//! `Spec`: one scenario read and validated once by the core and kept, built, for runs;
//! overrides are applied to the scenario's tree in the core ([`tree_with`]).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use etsmc_core::sim::schema::{Overridden, OverrideNames};
use etsmc_core::sim::{FieldPath, Scenario, ScenarioDesc, SimError, Value, schema};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_python, value};
use crate::errors::{Error, guard, panic_error};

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
            Spec::from_desc(py, desc, &tree.names)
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
            let columns = matches!(
                tree.get("graph").and_then(|g| g.get("edges")),
                Some(Value::Table(_))
            );
            drop(tree);
            let c = to_python(py, &schema::canonical(&desc, columns))?.cast_into::<PyDict>()?;
            Ok((Spec::from_desc(py, desc, &names)?, c))
        })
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
