//! `Spec`: one scenario read and validated once by the core, kept for runs, checks and
//! overrides (which are applied to its tree, not to a Python copy).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use etsmc_core::sim::{FieldPath, Scenario, ScenarioDesc, SimError, Value, schema};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{canonical, value};
use crate::errors::{Error, guard, panic_error};

/// A scenario read and built by the core (`Spec(dict)`); raises `ConfigError` (and its
/// subclasses) for anything that would stop a run, except a graph with unreachable
/// followers, which [`crate::sim::check`] reports and a run refuses.
#[pyclass(name = "Spec", frozen, module = "etsmc._etsmc")]
pub struct Spec {
    tree: Arc<Value>,
    built: Option<Arc<Scenario>>,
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
    fn from_tree(py: Python<'_>, tree: Value) -> PyResult<Spec> {
        let desc = schema::read(&tree).map_err(Error::from)?;
        let (m, n) = (desc.m, desc.n());
        let steps_given = ((desc.t_end / desc.dt).round() as usize).max(1);
        let built = match build_interruptible(py, desc)? {
            Ok(sc) => Some(Arc::new(sc)),
            Err(SimError::Unreachable { .. }) => None,
            Err(e) => return Err(Error::from(e).into()),
        };
        let steps = built.as_ref().map_or(steps_given, |sc| sc.steps());
        Ok(Spec {
            tree: Arc::new(tree),
            built,
            m,
            n,
            steps,
        })
    }

    /// The built scenario, or the error that keeps it from running.
    pub fn scenario(&self) -> Result<Arc<Scenario>, Error> {
        match &self.built {
            Some(sc) => Ok(Arc::clone(sc)),
            None => Err(schema::read(&self.tree)?
                .build()
                .err()
                .unwrap_or_else(|| SimError::config("graph", "could not be built"))
                .into()),
        }
    }

    /// The tree as read.
    pub fn tree(&self) -> &Value {
        &self.tree
    }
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
        guard(|| Spec::from_tree(py, value(data)))
    }

    /// A new spec with `overrides` (an iterable of `(key, value)`) applied to this one's
    /// tree, read and validated again.
    #[pyo3(signature = (overrides, /))]
    fn with_overrides(&self, py: Python<'_>, overrides: &Bound<'_, PyAny>) -> PyResult<Spec> {
        guard(|| {
            let pairs = self::overrides(overrides)?;
            let mut tree = (*self.tree).clone();
            for (path, v) in pairs {
                schema::apply_override(&mut tree, &path, v).map_err(Error::from)?;
            }
            Spec::from_tree(py, tree)
        })
    }

    /// The scenario with every default written out (see `convert::canonical`).
    fn canonical<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let desc = schema::read(&self.tree).map_err(Error::from)?;
            let columns = matches!(
                self.tree.get("graph").and_then(|g| g.get("edges")),
                Some(Value::Table(_))
            );
            canonical(py, &desc, columns)
        })
    }

    /// True when some follower's (or kind's) own trigger has no `rule`: it takes the
    /// keys it does not set from the scenario's trigger, so a `trigger.*` override
    /// changes it.
    fn follows_trigger(&self) -> bool {
        let partial = |v: &Value| {
            v.get("trigger")
                .is_some_and(|t| matches!(t, Value::Table(_)) && t.get("rule").is_none())
        };
        match self.tree.get("followers") {
            Some(Value::List(items)) => items.iter().any(partial),
            Some(table @ Value::Table(_)) => {
                matches!(table.get("kinds"), Some(Value::List(kinds)) if kinds.iter().any(partial))
            }
            _ => false,
        }
    }

    fn __repr__(&self) -> String {
        format!("Spec(m={}, n={}, steps={})", self.m, self.n, self.steps)
    }
}
