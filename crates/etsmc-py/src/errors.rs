//! The exception tree of `etsmc._etsmc` and the one mapping from core errors to it.
//!
//! ```text
//! EtsmcError(Exception)
//! ├── ConfigError(EtsmcError, ValueError)   .field
//! │   ├── ExpressionError                   .field, .column
//! │   └── GraphError                        .field == "graph", .unreachable
//! └── SimulationError                       .agent, .t, .value, .partial
//!     └── ZenoError                         .agent, .t, .t_zeno, .partial
//! ```
//! `create_exception!` takes one base, so the three classes under `ConfigError` (which
//! is also a `ValueError`) are made at module init by calling `type(name, bases, ns)`.
//! An interrupted run raises the interpreter's own `KeyboardInterrupt`.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

use etsmc_core::sim::{FieldPath, Seg, SimError};
use pyo3::IntoPyObjectExt;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::result::SimResult;

create_exception!(
    etsmc._etsmc,
    EtsmcError,
    PyException,
    "Base class of every error etsmc raises."
);
create_exception!(
    etsmc._etsmc,
    SimulationError,
    EtsmcError,
    "A run failed (a state became NaN or infinite). Attributes: `agent` (0 = leader), \
     `t`, `value`, and `partial`, the result up to the last completed step."
);

create_exception!(
    etsmc._etsmc,
    ZenoError,
    SimulationError,
    "A located run found a follower whose events accumulate (Zeno) and the scenario says \
     simulation.on_zeno = \"error\". Attributes: `agent` (1..N), `t` (when it was found), \
     `t_zeno` (the estimated accumulation time), and `partial`, the result up to `t`."
);

static CONFIG_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static EXPRESSION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static GRAPH_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

const CONFIG_DOC: &str = "A scenario is invalid. Also a ValueError. `field` names the \
    offending entry, e.g. \"trigger.rule\" or \"followers[2].x0\"; `path` is the same \
    as a tuple of keys and positions, e.g. (\"followers\", 2, \"x0\").";
const EXPRESSION_DOC: &str = "An expression does not compile. `field` names it, `column` \
    is the 1-based column of the fault in its source.";
const GRAPH_DOC: &str = "The graph leaves followers unreachable from the leader (H = L + B \
    is singular). `field` is \"graph\", `unreachable` the follower numbers (1..N).";

/// `type(name, bases, {"__module__": "etsmc._etsmc", "__doc__": doc})`.
fn new_class<'py>(
    py: Python<'py>,
    name: &str,
    bases: Bound<'py, PyTuple>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", "etsmc._etsmc")?;
    ns.set_item("__doc__", doc)?;
    let ty = py
        .get_type::<PyType>()
        .call1((name, bases, ns))?
        .cast_into::<PyType>()?;
    Ok(ty.unbind())
}

fn config_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    CONFIG_ERROR
        .get_or_try_init(py, || {
            let bases = PyTuple::new(
                py,
                [py.get_type::<EtsmcError>(), py.get_type::<PyValueError>()],
            )?;
            new_class(py, "ConfigError", bases, CONFIG_DOC)
        })
        .map(|t| t.bind(py))
}

fn config_subclass<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
    doc: &str,
) -> PyResult<&'py Bound<'py, PyType>> {
    cell.get_or_try_init(py, || {
        let bases = PyTuple::new(py, [config_error(py)?.clone()])?;
        new_class(py, name, bases, doc)
    })
    .map(|t| t.bind(py))
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("EtsmcError", py.get_type::<EtsmcError>())?;
    m.add("ConfigError", config_error(py)?)?;
    m.add(
        "ExpressionError",
        config_subclass(py, &EXPRESSION_ERROR, "ExpressionError", EXPRESSION_DOC)?,
    )?;
    m.add(
        "GraphError",
        config_subclass(py, &GRAPH_ERROR, "GraphError", GRAPH_DOC)?,
    )?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("ZenoError", py.get_type::<ZenoError>())?;
    Ok(())
}

/// A `ConfigError` found in Python (a value the typed classes cannot even hold, such as
/// a ragged array), made as the core's are: `.field` is `field` rendered as the core
/// renders a path, `.path` its keys and positions (both None without a field).
#[pyfunction]
#[pyo3(name = "config_error")]
pub fn py_config_error(
    py: Python<'_>,
    field: Option<&str>,
    message: String,
) -> PyResult<Py<PyAny>> {
    let attrs = match field {
        Some(text) => {
            let p = FieldPath::from(text);
            [("field", obj(py, p.to_string())?), ("path", path(py, &p)?)]
        }
        None => [("field", py.None()), ("path", py.None())],
    };
    Ok(raise(config_error(py)?, message, &attrs)?
        .into_value(py)
        .into_any())
}

/// A core error on its way to Python, with the partial result of a failed run.
pub struct Error {
    /// What went wrong.
    pub error: SimError,
    /// The result up to the failure (runs only).
    pub partial: Option<Py<SimResult>>,
}

impl From<SimError> for Error {
    fn from(error: SimError) -> Self {
        Error {
            error,
            partial: None,
        }
    }
}

/// Instantiates `ty(message)` and sets the attributes on the instance.
fn raise(ty: &Bound<'_, PyType>, message: String, attrs: &[(&str, Py<PyAny>)]) -> PyResult<PyErr> {
    let exc = ty.call1((message,))?;
    for (name, value) in attrs {
        exc.setattr(*name, value)?;
    }
    Ok(PyErr::from_value(exc))
}

impl Error {
    fn into_pyerr(self, py: Python<'_>) -> PyResult<PyErr> {
        let message = self.error.to_string();
        match self.error {
            SimError::Config { field, .. } => raise(
                config_error(py)?,
                message,
                &[
                    ("field", obj(py, field.to_string())?),
                    ("path", path(py, &field)?),
                ],
            ),
            SimError::Expression { field, column, .. } => raise(
                config_subclass(py, &EXPRESSION_ERROR, "ExpressionError", EXPRESSION_DOC)?,
                message,
                &[
                    ("field", obj(py, field.to_string())?),
                    ("path", path(py, &field)?),
                    ("column", obj(py, column)?),
                ],
            ),
            SimError::Unreachable { followers } => raise(
                config_subclass(py, &GRAPH_ERROR, "GraphError", GRAPH_DOC)?,
                message,
                &[
                    ("field", obj(py, "graph")?),
                    ("path", path(py, &FieldPath::root().key("graph"))?),
                    ("unreachable", obj(py, followers)?),
                ],
            ),
            SimError::Zeno { agent, t, t_zeno } => {
                let partial = partial_of(py, self.partial);
                raise(
                    &py.get_type::<ZenoError>(),
                    message,
                    &[
                        ("agent", obj(py, agent)?),
                        ("t", obj(py, t)?),
                        ("t_zeno", obj(py, t_zeno)?),
                        ("value", py.None()),
                        ("partial", partial),
                    ],
                )
            }
            // The step size that collapsed, or the value that is not finite.
            SimError::StepSize {
                agent, t, h: value, ..
            }
            | SimError::NonFinite {
                agent, t, value, ..
            } => {
                let partial = partial_of(py, self.partial);
                raise(
                    &py.get_type::<SimulationError>(),
                    message,
                    &[
                        ("agent", obj(py, agent)?),
                        ("t", obj(py, t)?),
                        ("value", obj(py, value)?),
                        ("partial", partial),
                    ],
                )
            }
            SimError::Interrupted { .. } => Ok(PyKeyboardInterrupt::new_err(message)),
        }
    }
}

fn partial_of(py: Python<'_>, partial: Option<Py<SimResult>>) -> Py<PyAny> {
    match partial {
        Some(p) => p.into_any(),
        None => py.None(),
    }
}

/// The path as a tuple of keys (str) and positions (int; followers 1..N).
fn path(py: Python<'_>, p: &FieldPath) -> PyResult<Py<PyAny>> {
    let items = p
        .segments()
        .iter()
        .map(|s| match s {
            Seg::Key(k) => obj(py, k.as_str()),
            Seg::Index(i) => obj(py, *i),
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyTuple::new(py, items)?.into_any().unbind())
}

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> PyResult<Py<PyAny>> {
    v.into_bound_py_any(py).map(Bound::unbind)
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        Python::attach(|py| e.into_pyerr(py).unwrap_or_else(|err| err))
    }
}

/// Runs `f`, turning a Rust panic into `EtsmcError` (never an abort, never a
/// `PanicException`).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| Err(panic_error(payload)))
}

/// `EtsmcError` carrying a panic's message.
pub fn panic_error(payload: Box<dyn Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| String::from("unknown panic payload"));
    EtsmcError::new_err(format!("internal error (Rust panic): {what}"))
}
