//! `etsmc._etsmc`: the compiled half of the `etsmc` Python package.
//!
//! Thin by design: [`convert`] turns Python objects into the core's scenario tree, which
//! the core reads and validates into a [`spec::Spec`];
//! [`sim`] builds and runs it with the interpreter released and hands the columns back
//! as a [`result::SimResult`] of numpy arrays that own the Rust buffers, [`errors`] maps core errors onto a small
//! exception tree. No control logic lives here.

mod args;
mod convert;
mod errors;
mod expr;
mod result;
mod sim;
mod spec;

use etsmc_core::sim::{RULES, rule_parameters, schema};
use pyo3::prelude::*;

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

#[pymodule]
fn _etsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<result::SimResult>()?;
    m.add_class::<spec::Spec>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::check, m)?)?;
    m.add_function(wrap_pyfunction!(sim::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(expr::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(py_rule_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("RULES", RULES.to_vec())?;
    // The scenario format's keys, for the Python docs and messages (the reader is Rust's).
    m.add("SECTIONS", schema::SECTIONS.to_vec())?;
    m.add("SIMULATION_KEYS", schema::SIMULATION_KEYS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
