//! The simulation harness (feature `sim`, std): README, Semantics.
//!
//! Build a [`Scenario`] from a [`ScenarioSpec`] (validated once), then [`run`] it. The
//! `local` law runs through [`crate::local_tick`], the same code as the
//! microcontroller [`crate::Agent`].

mod desc;
mod error;
mod expr_model;
mod graph;
mod harness;
mod kernels;
mod model;
pub mod preset;
mod record;
mod scenario;
mod stats;
mod sweep;

pub use desc::{
    AgentDesc, FollowerKind, FollowerTable, RULES, ScenarioDesc, TriggerDesc, rule_parameters,
};
pub use error::SimError;
pub use expr_model::{AgentExprs, ExprModel};
pub use graph::{EIGEN_LIMIT, Graph, GraphReport};
pub use harness::{CHUNK, PARALLEL_MIN, SimFailure, run, run_with};
pub use model::{FieldFn, FnModel, ForcingFn, Model};
pub use record::{EventLog, SimOutput, Summary, Trajectory};
pub use scenario::{DENSE_LIMIT, Law, OutputEstimate, Recording, Scenario, ScenarioSpec};
pub use sweep::sweep;
