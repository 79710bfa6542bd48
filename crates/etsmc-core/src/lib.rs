//! # etsmc-core
//!
//! Event-triggered sliding-mode consensus control (Sinha & Mishra 2017), as a
//! `#![no_std]`, allocation-free agent for microcontrollers plus, behind the `sim`
//! feature, a simulation harness that drives the very same agent code.
//!
//! * [`ReachingLaw`]: `K |s|^tau sign(s)`, element-wise, `f32` or `f64`.
//! * [`TriggerParams`] / [`Trigger`]: every trigger rule (README, Semantics): `sinha2017`,
//!   `periodic`, `static`, `relative`, `decaying`, `dynamic`, with dwell time and
//!   heartbeat, as one state machine per agent whose [`Decision`] carries the reason,
//!   the signal, `g` and the threshold.
//! * [`Agent`]: the distributed `local` law with fixed neighbour capacity `N` and state
//!   dimension `M` (const generics). For `f32`, `M = 1`, `N = 8`:
//!   `size_of::<Agent<f32, 1, 8>>() == 240` bytes.
//!   Times are `T` too: in `f32` the 1e-9 relative slack of the interval tests is below
//!   the type's resolution, so on a long horizon `periodic(h)` may skip ticks; run the
//!   clock in `f64` (or restart it) where that matters.
//! * `sim` (feature, std): graphs and their checks, the `paper`, `cancel` and `local`
//!   laws, fixed-step RK4, event logs and trajectories as columns, the paper's preset.
//!
//! Parameters are validated once (`::new(..) -> Result<_, ConfigError>`, the error names
//! the field); the per-tick `step` functions are infallible.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Component loops index several slices in step; iterator chains would hide the maths.
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "std")]
extern crate std;

mod agent;
mod error;
mod local;
mod reaching;
mod real;
mod rule;
mod trigger;

#[cfg(feature = "sim")]
pub mod expr;
#[cfg(feature = "sim")]
pub mod sim;

pub use agent::{Agent, AgentOutput, AgentParams, Broadcast};
pub use error::ConfigError;
pub use local::{
    Dynamics, LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, Neighbourhood,
    local_tick,
};
pub use reaching::ReachingLaw;
pub use real::{Real, elapsed_reached, norm, sign};
pub use rule::{Rule, SignalKind, SignalMode, TriggerParams};
pub use trigger::{Decision, Reason, Trigger, TriggerState};
