//! The `Result` class: the columns of one run as numpy arrays that own the Rust buffers,
//! and the builders that move a [`SimOutput`]'s columns into them. Used by [`crate::sim`]
//! (a finished run) and [`crate::errors`] (the partial result of a failed one).

use etsmc_core::sim::{EventColumns, SimOutput, Summary, Trajectory};
use numpy::{Element, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The outcome of one run, as columns of numpy arrays that own the Rust buffers.
///
/// The arrays are made once, when the run ends (moving each `Vec` into numpy), and are
/// read-only; every call of a `*_columns` method returns a new dict of the same arrays.
#[pyclass(name = "Result", frozen, module = "etsmc._etsmc")]
pub struct SimResult {
    /// State dimension.
    #[pyo3(get)]
    m: usize,
    /// Number of followers.
    #[pyo3(get)]
    n: usize,
    /// Step.
    #[pyo3(get)]
    dt: f64,
    /// Steps completed.
    #[pyo3(get)]
    steps: usize,
    trajectory: Option<Py<PyDict>>,
    events: Option<Py<PyDict>>,
    summary: Py<PyDict>,
    /// A located run stopped at a Zeno follower: `(agent, t, t_zeno)`, else `None`.
    #[pyo3(get)]
    zeno: Option<(usize, f64, f64)>,
}

/// `x` for m = 1, else `x_0, x_1, ...`.
fn component_names(name: &str, m: usize) -> Vec<String> {
    if m == 1 {
        vec![String::from(name)]
    } else {
        (0..m).map(|c| format!("{name}_{c}")).collect()
    }
}

/// Moves `v` into a read-only numpy array under `key`.
fn put<T: Element>(d: &Bound<'_, PyDict>, key: &str, v: Vec<T>) -> PyResult<()> {
    let arr = PyArray1::from_vec(d.py(), v);
    let kw = PyDict::new(d.py());
    kw.set_item("write", false)?;
    arr.call_method("setflags", (), Some(&kw))?;
    d.set_item(key, arr)
}

fn put_components(d: &Bound<'_, PyDict>, name: &str, cols: Vec<Vec<f64>>) -> PyResult<()> {
    let names = component_names(name, cols.len());
    for (key, col) in names.iter().zip(cols) {
        put(d, key, col)?;
    }
    Ok(())
}

fn trajectory_dict(py: Python<'_>, tr: Trajectory) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    put(&d, "t", tr.t)?;
    put(&d, "agent", tr.agent)?;
    put_components(&d, "x", tr.x)?;
    put_components(&d, "e", tr.e)?;
    put_components(&d, "sigma", tr.sigma)?;
    put_components(&d, "u", tr.u)?;
    Ok(d.unbind())
}

/// The log's columns; a sampled run's `t` and `iet` computed from `step` here (the
/// run does not store them: `EventColumns::times`), in parallel without the interpreter.
fn events_dict(
    py: Python<'_>,
    ev: EventColumns,
    dt: f64,
    threads: Option<usize>,
) -> PyResult<Py<PyDict>> {
    let (t, iet) = py.detach(|| ev.times(dt, threads));
    let d = PyDict::new(py);
    put(&d, "agent", ev.agent)?;
    put(&d, "k", ev.k)?;
    put(&d, "step", ev.step)?;
    put(&d, "t", t)?;
    put(&d, "iet", iet)?;
    put(&d, "iet_steps", ev.iet_steps)?;
    put(&d, "reason", ev.reason)?; // Reason::code: `_frames.py` reads it as an Enum
    put(&d, "s", ev.s)?;
    put(&d, "g", ev.g)?;
    put_components(&d, "u", ev.u)?;
    Ok(d.unbind())
}

pub fn summary_dict(py: Python<'_>, s: Summary) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    put(&d, "agent", s.agent)?;
    put(&d, "events", s.events)?;
    put(&d, "events_per_step", s.events_per_step)?;
    put(&d, "iet_min", s.iet_min)?;
    put(&d, "iet_median", s.iet_median)?;
    put(&d, "iet_max", s.iet_max)?;
    put(&d, "settling_time", s.settling_time)?;
    put(&d, "final_error", s.final_error)?;
    put(&d, "rms_error", s.rms_error)?;
    put(&d, "rms_error_tail", s.rms_error_tail)?;
    put(&d, "control_effort", s.control_effort)?;
    Ok(d.unbind())
}

impl SimResult {
    /// The result of a run on `threads` worker threads (the event times are computed
    /// on as many).
    pub fn new(
        py: Python<'_>,
        out: SimOutput<EventColumns>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        Ok(SimResult {
            m: out.m,
            n: out.n,
            dt: out.dt,
            steps: out.steps,
            trajectory: out.trajectory.map(|t| trajectory_dict(py, t)).transpose()?,
            events: out
                .events
                .map(|e| events_dict(py, e, out.dt, threads))
                .transpose()?,
            summary: summary_dict(py, out.summary)?,
            zeno: out.zeno.map(|z| (z.agent, z.t, z.t_zeno)),
        })
    }
}

fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
}

fn fresh<'py>(py: Python<'py>, d: &Option<Py<PyDict>>) -> PyResult<Option<Bound<'py, PyDict>>> {
    d.as_ref().map(|d| d.bind(py).copy()).transpose()
}

#[pymethods]
impl SimResult {
    /// Trajectory columns (`t`, `agent`, `x..`, `e..`, `sigma..`, `u..`), or `None` when
    /// it was not recorded. e, sigma and u are NaN on the leader's rows.
    fn trajectory_columns<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        fresh(py, &self.trajectory)
    }

    /// Event-log columns (`agent`, `k`, `step`, `t`, `iet`, `iet_steps`, `reason`, `s`, `g`,
    /// `u..`), or `None`. `k`, `step` (`t = step * dt`) and `iet_steps` are uint32; `iet`
    /// is NaN and `iet_steps` 0 at k = 0; `reason` is uint8: 0 init, 1 trigger,
    /// 2 heartbeat, 3 zeno.
    fn events_columns<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        fresh(py, &self.events)
    }

    /// Per-follower summary columns (always recorded).
    fn summary_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.summary.bind(py).copy()
    }

    fn __repr__(&self) -> String {
        format!(
            "Result(m={}, n={}, dt={}, steps={}, trajectory={}, events={})",
            self.m,
            self.n,
            self.dt,
            self.steps,
            py_bool(self.trajectory.is_some()),
            py_bool(self.events.is_some())
        )
    }
}
