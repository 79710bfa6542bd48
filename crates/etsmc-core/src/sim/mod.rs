//! The simulation harness (feature `sim`, std): README, Semantics.
//!
//! Build a [`Scenario`] from a [`ScenarioSpec`] (validated once), then [`run`] it. The
//! `local` law runs through [`crate::local_tick`], the same code as the
//! microcontroller [`crate::Agent`].

mod blame;
mod central_law;
mod chunk_log;
mod chunks;
mod desc;
mod dopri;
mod error;
mod event_columns;
mod events;
mod expr_model;
mod failure;
mod follower_triggers;
mod graph;
mod harness;
mod kernels;
mod local_pass;
mod located;
mod lu;
mod model;
mod path;
pub mod preset;
mod probe;
mod record;
mod scenario;
pub mod schema;
mod stats;
mod sweep;
mod threads;
mod value;
mod wide;
mod zeno;

pub use chunks::{CHUNK, PARALLEL_MIN};
pub use desc::{
    AgentDesc, FollowerKind, FollowerTable, RULES, ScenarioDesc, TriggerDesc, rule_parameters,
};
pub use dopri::Method;
pub use error::SimError;
pub use event_columns::{EventColumns, LOG_STEPS_MAX, OwnTimes, grid_time};
pub use events::{Events, LOCATED_LIMIT, Located, OnZeno};
pub use expr_model::{AgentExprs, ExprModel};
pub use failure::SimFailure;
pub use follower_triggers::FollowerTriggers;
pub use graph::{EIGEN_LIMIT, Graph, GraphReport, MAX_FOLLOWERS};
pub use harness::{OutputEstimate, run, run_columns, run_with};
pub use located::WATCH_POINTS;
pub use model::{FieldFn, FnModel, ForcingFn, Model};
pub use path::{FieldPath, Seg};
pub use record::{EventLog, SimOutput, Summary, Trajectory};
pub use scenario::{DENSE_LIMIT, Law, Recording, Scenario, ScenarioSpec};
pub use sweep::{sweep, sweep_overrides};
pub use threads::MAX_THREADS;
pub use value::Value;
pub use zeno::{ZenoHit, zeno_time};
