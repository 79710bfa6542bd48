//! `etsmc._etsmc`: the compiled half of the `etsmc` Python package.
//!
//! Thin by design: [`convert`] turns Python objects into the core's scenario tree, which
//! the core reads and validates into a [`spec::Spec`], and the tree of the canonical form
//! the core writes back into Python objects ([`followers`] reads a long list
//! of followers, objects or dicts, into the columns of the table it stands for, without
//! an object each; [`grouping`] numbers their kinds);
//! [`sim`] builds and runs it with the interpreter released and hands the columns back
//! as a [`result::SimResult`] of numpy arrays that own the Rust buffers, [`errors`] maps core errors onto a small
//! exception tree. No control logic lives here.

mod args;
mod convert;
mod errors;
mod expr;
mod followers;
mod grouping;
mod heap;
mod huge_pages;
mod parts;
mod result;
mod sim;
mod spec;

use etsmc_core::sim::preset::constants as paper;
use etsmc_core::sim::{RULES, rule_parameters, schema};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The parameters a trigger rule takes, as `(name, default)` pairs (`default` is
/// `None` for a required parameter), or `None` for an unknown rule.
#[pyfunction(name = "rule_parameters")]
fn py_rule_parameters(rule: &str) -> Option<Vec<(&'static str, Option<f64>)>> {
    rule_parameters(rule).map(|p| p.to_vec())
}

/// Panics on purpose: lets the tests check that a Rust panic becomes `EtsmcError`.
#[pyfunction]
fn _panic_for_tests(message: &str) -> PyResult<()> {
    errors::guard(|| panic!("{message}"))
}

/// The schema's defaults of the optional keys the Python classes hold as keyword fields,
/// by `section.key` (`schema::DEFAULTS`).
fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for &(key, v) in schema::DEFAULTS {
        match v {
            schema::DefaultValue::Count(n) => d.set_item(key, n)?,
            schema::DefaultValue::Number(x) => d.set_item(key, x)?,
            schema::DefaultValue::Text(s) => d.set_item(key, s)?,
        }
    }
    Ok(d)
}

/// The numbers of the paper's example (`etsmc_core::sim::preset::constants`), for
/// `etsmc.presets` and `etsmc.compare`: one copy of them, the core's.
fn paper_constants(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (key, v) in [
        ("K", paper::K),
        ("tau", paper::TAU),
        ("g1", paper::G1),
        ("g2", paper::G2),
        ("c0", paper::C0),
        ("c1", paper::C1),
        ("beta", paper::BETA),
        ("t_end", paper::T_END),
        ("dt", paper::DT),
        ("amplitude_matched", paper::AMPLITUDE_MATCHED),
        ("amplitude_mismatched", paper::AMPLITUDE_MISMATCHED),
    ] {
        d.set_item(key, v)?;
    }
    let rows: Vec<Vec<f64>> = paper::ADJACENCY.chunks(4).map(<[f64]>::to_vec).collect();
    d.set_item("adjacency", rows)?;
    d.set_item("pinning", paper::PINNING.to_vec())?;
    d.set_item("x0", paper::X0.to_vec())?;
    d.set_item("formation", paper::FORMATION.to_vec())?;
    Ok(d)
}

/// The system allocator, with large blocks on huge pages ([`huge_pages`]).
#[global_allocator]
static ALLOCATOR: huge_pages::HugePages = huge_pages::HugePages;

#[pymodule]
fn _etsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    huge_pages::configure();
    errors::register(m)?;
    m.add_class::<result::SimResult>()?;
    m.add_class::<spec::Spec>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::check, m)?)?;
    m.add_function(wrap_pyfunction!(sim::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(expr::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(followers::group_followers, m)?)?;
    m.add_function(wrap_pyfunction!(parts::follower_columns, m)?)?;
    m.add_function(wrap_pyfunction!(parts::edge_columns, m)?)?;
    m.add_function(wrap_pyfunction!(parts::check_graph, m)?)?;
    m.add_function(wrap_pyfunction!(parts::adjacency, m)?)?;
    m.add_function(wrap_pyfunction!(errors::py_config_error, m)?)?;
    m.add_function(wrap_pyfunction!(expr::simd_level, m)?)?;
    m.add_function(wrap_pyfunction!(py_rule_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("RULES", RULES.to_vec())?;
    m.add("PAPER", paper_constants(m.py())?)?;
    // The scenario format's keys, for the Python docs and messages (the reader is Rust's).
    m.add("SECTIONS", schema::SECTIONS.to_vec())?;
    m.add("SIMULATION_KEYS", schema::SIMULATION_KEYS.to_vec())?;
    m.add("LOCATED_KEYS", schema::LOCATED_KEYS.to_vec())?;
    m.add("GRAPH_KEYS", schema::GRAPH_KEYS.to_vec())?;
    m.add("LEADER_KEYS", schema::LEADER_KEYS.to_vec())?;
    m.add("FOLLOWER_KEYS", schema::FOLLOWER_KEYS.to_vec())?;
    m.add("TABLE_KEYS", schema::TABLE_KEYS.to_vec())?;
    m.add("KIND_KEYS", schema::KIND_KEYS.to_vec())?;
    m.add("AS_LIST", schema::AS_LIST)?;
    m.add("GROUP_MIN", followers::GROUP_MIN)?;
    m.add("CONTROLLER_KEYS", schema::CONTROLLER_KEYS.to_vec())?;
    m.add("TRIGGER_OPTIONS", schema::TRIGGER_OPTIONS.to_vec())?;
    m.add("EDGE_COLUMNS", schema::EDGE_COLUMNS.to_vec())?;
    m.add("DEFAULTS", defaults(m.py())?)?;
    // The expression language's functions, with their number of arguments.
    m.add(
        "FUNCTIONS",
        etsmc_core::expr::functions().collect::<Vec<_>>(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
