//! The parts of a scenario that Python classes hold apart from one, read by the
//! scenario's reader when the classes are made: the numpy columns of `FollowerTable`
//! and `EdgeColumns`, and the `[graph]` table of `Graph`'s constructors. The classes
//! check nothing themselves, so every message about these values is the reader's.

use etsmc_core::sim::{Value, schema};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::value;
use crate::errors::{Error, guard};

/// A named Python value as an entry of the reader's tree.
fn read<'a>((name, v): (&'a str, &Bound<'_, PyAny>)) -> (&'a str, Value) {
    (name, value(v))
}

/// A follower table's columns `kind` (uint32), `x0` and `offset` (float64, N m values
/// row-major).
pub type TableArrays<'py> = (
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// Edge columns `i`, `j` (uint32) and `w` (float64).
type EdgeColumns<'py> = (
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
);

/// The columns of a follower table of `kinds` (a list of the kinds' tables) and state
/// dimension `m`, as the reader reads a table's `kind`, `x0` and `offset`
/// (docs/scenario.md), checked as a scenario's are: each kind's dynamics and
/// disturbance (m expressions), lengths, finite values, kind numbers. Raises
/// `ConfigError`.
#[pyfunction]
pub fn follower_columns<'py>(
    py: Python<'py>,
    kinds: &Bound<'py, PyAny>,
    m: usize,
    kind: &Bound<'py, PyAny>,
    x0: &Bound<'py, PyAny>,
    offset: &Bound<'py, PyAny>,
) -> PyResult<TableArrays<'py>> {
    guard(|| {
        let tree = Value::table(
            [
                ("kinds", kinds),
                ("kind", kind),
                ("x0", x0),
                ("offset", offset),
            ]
            .map(read),
        );
        let c = schema::follower_columns(&tree, m).map_err(Error::from)?;
        Ok((
            PyArray1::from_vec(py, c.kind),
            PyArray1::from_vec(py, c.x0),
            PyArray1::from_vec(py, c.offset),
        ))
    })
}

/// Edge columns `i`, `j` (uint32) and `w` (float64), as the reader reads
/// `graph.edges = {i, j, w}`. Raises `ConfigError`.
#[pyfunction]
pub fn edge_columns<'py>(
    py: Python<'py>,
    i: &Bound<'py, PyAny>,
    j: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
) -> PyResult<EdgeColumns<'py>> {
    guard(|| {
        let tree = Value::table([("i", i), ("j", j), ("w", w)].map(read));
        let c = schema::edge_columns(&tree).map_err(Error::from)?;
        Ok((
            PyArray1::from_vec(py, c.i),
            PyArray1::from_vec(py, c.j),
            PyArray1::from_vec(py, c.w),
        ))
    })
}

/// Reads a `[graph]` table as the scenario's reader does (types, shapes, follower
/// numbers from 1). Raises `ConfigError`.
#[pyfunction]
pub fn check_graph(graph: &Bound<'_, PyAny>) -> PyResult<()> {
    guard(|| Ok(schema::check_graph(&value(graph)).map_err(Error::from)?))
}

/// The dense N x N adjacency (`A[i-1, j-1] = a_ij`) of a `[graph]` table, N its number
/// of pinning gains, built with every check of a scenario's graph but reachability.
/// Raises `ConfigError`.
#[pyfunction]
pub fn adjacency<'py>(
    py: Python<'py>,
    graph: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(|| {
        let g = schema::graph_of(&value(graph)).map_err(Error::from)?;
        let n = g.len();
        let mut rows = vec![vec![0.0; n]; n];
        for (i, row) in rows.iter_mut().enumerate() {
            for (j, w) in g.neighbours(i) {
                row[j] = w;
            }
        }
        Ok(PyArray2::from_vec2(py, &rows)?)
    })
}
