//! `evaluate`: one expression of the scenario language at many points, for checking an
//! expression before a run (and for testing the compiler against numpy).

use etsmc_core::expr::ExprSet;
use etsmc_core::sim::SimError;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{Error, guard};

fn compile_error(e: etsmc_core::expr::ExprError) -> PyErr {
    Error::from(SimError::from(e)).into()
}

/// Evaluates `source` at the points `(t[k], x[k])`. `x` is 1-D for m = 1 or 2-D with
/// one row per point for m > 1; `definitions` are `(name, source)` pairs. Compile errors
/// raise `ExpressionError` naming `field` and the column.
#[pyfunction]
#[pyo3(signature = (source, t, x, /, *, definitions=Vec::new(), field="expression"))]
pub fn evaluate<'py>(
    py: Python<'py>,
    source: &str,
    t: PyReadonlyArray1<'py, f64>,
    x: &Bound<'py, PyAny>,
    definitions: Vec<(String, String)>,
    field: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    guard(|| {
        let t = t.as_slice()?;
        let (m, xs): (usize, Vec<f64>) = if let Ok(x1) = x.extract::<PyReadonlyArray1<f64>>() {
            (1, x1.as_slice()?.to_vec())
        } else {
            let x2: PyReadonlyArray2<f64> = x.extract()?;
            let view = x2.as_array();
            (view.ncols(), view.iter().copied().collect())
        };
        if m == 0 || xs.len() != t.len() * m {
            return Err(Error::from(SimError::config(
                "x",
                format!(
                    "needs one state per time point ({} points, m >= 1), got {} values",
                    t.len(),
                    xs.len()
                ),
            ))
            .into());
        }
        let mut set = ExprSet::new(m, &definitions).map_err(compile_error)?;
        let id = set.add(field, source).map_err(compile_error)?;
        let mut slots = vec![0.0; set.time_slots()];
        let out: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(k, &tk)| {
                set.prepare(tk, &mut slots);
                set.eval(id, tk, &xs[k * m..(k + 1) * m], &slots)
            })
            .collect();
        Ok(PyArray1::from_vec(py, out))
    })
}

/// The SIMD level the expression functions run on, on this CPU (`"avx512"`, `"avx2"`, ...).
#[pyfunction]
pub fn simd_level() -> &'static str {
    etsmc_core::expr::math::simd_level()
}
