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
//!   `size_of::<Agent<f32, 1, 8>>() == 256` bytes. Its time is an integer tick count
//!   (`u64`) of a fixed period `dt`: the trigger's intervals (period, dwell time,
//!   heartbeat) are whole numbers of ticks, so they are exact on any horizon, in `f32` as
//!   in `f64`; only the time handed to the drift and to a decaying threshold,
//!   `tick * dt`, is rounded to `T`. Calls in the wrong order (a slot the agent does not
//!   have, `step` before `init` or at a tick that is not later, the leader's state given
//!   to an agent that is not pinned or missing for one that is) are an [`AgentError`].
//! * `sim` (feature, std): graphs and their checks, the `paper`, `cancel` and `local`
//!   laws, fixed-step RK4, event logs and trajectories as columns, the paper's preset.
//!
//! Parameters are validated once (`::new(..) -> Result<_, ConfigError>`, the error names
//! the field), in the agent's own scalar type: an `f32` agent is configured without `f64`
//! arithmetic. The per-tick `step` functions do no more than check the call order.
//!
//! ## A firmware loop
//!
//! A follower that hears one neighbour (weight 0.5) and the leader (weight 1), under the
//! paper's trigger on the gap of its sliding variable, ticked at 1 kHz. In firmware the
//! plant is the hardware and the broadcasts come from a radio; here a toy plant
//! `x' = -x + u` and a neighbour and a leader that stand still:
//!
//! ```
//! use etsmc_core::{Agent, AgentParams, Broadcast, ReachingLaw, SignalKind, SignalMode,
//!                  TriggerParams};
//!
//! # fn main() -> Result<(), Box<dyn core::error::Error>> {
//! let dt = 1e-3f32;
//! let trigger = TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0)?
//!     .with_signal(SignalKind::Sigma, SignalMode::Gap)?
//!     .with_max_interval(0.5)?; // a heartbeat at least every 500 ticks
//! let params = AgentParams::new(ReachingLaw::new(2.0, 0.5)?, trigger, 1.0, [0.0], dt)?;
//! let mut agent = Agent::<f32, 1, 4>::new(params, &[0.5])?; // d_i = 0.5, b_i = 1
//! let drift = |_t: f32, x: &[f32], f: &mut [f32]| f[0] = -x[0];
//!
//! let mut x = 2.0f32;
//! agent.receive(0, &Broadcast { x: [1.0], v: [0.0] })?; // the neighbour's last message
//! agent.observe_leader([1.0], [0.0])?;                   // the leader's state and rate
//! let mut u = agent.init(0, &[x], &[-x], &drift)?.u[0];
//! let mut sent = 1;
//! for tick in 1..=5_000u64 {
//!     x += dt * (-x + u);                                 // the plant, over one tick
//!     let out = agent.step(tick, &[x], &[-x + u], &drift)?;
//!     u = out.u[0];                                       // the control to apply now
//!     if let Some(message) = out.broadcast {
//!         sent += 1;                                      // radio.send(&message)
//!         let _ = message;
//!     }
//! }
//! assert!((x - 1.0).abs() < 0.05, "x = {x}");             // with its neighbour and leader
//! assert!(sent < 5_000, "{sent} broadcasts");             // fewer than one per tick
//! // A wiring bug is an error, not ignored: the agent has one neighbour slot.
//! assert!(agent.receive(1, &Broadcast { x: [0.0], v: [0.0] }).is_err());
//! # Ok(())
//! # }
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Component loops index several slices in step; iterator chains would hide the maths.
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "std")]
extern crate std;

mod agent;
mod clock;
mod error;
#[cfg(feature = "sim")]
mod fixed_rule;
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
pub use error::{AgentError, ConfigError};
pub use local::{
    Dynamics, LeaderView, LocalInput, LocalLaw, LocalMemory, LocalScratch, Neighbourhood,
    local_tick,
};
pub use reaching::ReachingLaw;
pub use real::{Real, elapsed_reached, norm, sign};
pub use rule::{Rule, SignalKind, SignalMode, TriggerParams};
pub use trigger::{Decision, Elapsed, Reason, Trigger, TriggerState};
