//! The types of the C interface: storage, configuration, outputs, codes.
//!
//! The storage sizes are upper bounds checked at compile time for the target being built
//! (`glue.rs`); on a 64-bit host they are exact (the `storage_is_exact_on_the_host` test).

use core::ffi::c_void;

/// The alignment every agent storage needs, in bytes.
pub const ETSMC_AGENT_ALIGN: usize = 8;
/// Bytes of an `f32` agent with room for 4 neighbours.
pub const ETSMC_AGENT_F32_N4_SIZE: usize = 232;
/// `ETSMC_AGENT_F32_N4_SIZE` in 8-byte words.
pub const ETSMC_AGENT_F32_N4_WORDS: usize = 29;
/// Bytes of an `f32` agent with room for 8 neighbours.
pub const ETSMC_AGENT_F32_N8_SIZE: usize = 280;
/// `ETSMC_AGENT_F32_N8_SIZE` in 8-byte words.
pub const ETSMC_AGENT_F32_N8_WORDS: usize = 35;
/// Bytes of an `f64` agent with room for 4 neighbours.
pub const ETSMC_AGENT_F64_N4_SIZE: usize = 392;
/// `ETSMC_AGENT_F64_N4_SIZE` in 8-byte words.
pub const ETSMC_AGENT_F64_N4_WORDS: usize = 49;
/// Bytes of an `f64` agent with room for 8 neighbours.
pub const ETSMC_AGENT_F64_N8_SIZE: usize = 488;
/// `ETSMC_AGENT_F64_N8_SIZE` in 8-byte words.
pub const ETSMC_AGENT_F64_N8_WORDS: usize = 61;

// The storage structs are exactly the sizes the header states.
const _: () = assert!(
    size_of::<EtsmcAgentF32N4>() == ETSMC_AGENT_F32_N4_SIZE
        && size_of::<EtsmcAgentF32N8>() == ETSMC_AGENT_F32_N8_SIZE
        && size_of::<EtsmcAgentF64N4>() == ETSMC_AGENT_F64_N4_SIZE
        && size_of::<EtsmcAgentF64N8>() == ETSMC_AGENT_F64_N8_SIZE
);

/// Storage for an `f32` agent with room for 4 neighbours (opaque; set up by
/// `etsmc_f32_n4_new`).
#[repr(C)]
pub struct EtsmcAgentF32N4 {
    /// Not to be read or written: the agent's state, laid out by the library.
    pub opaque: [u64; ETSMC_AGENT_F32_N4_WORDS],
}

/// Storage for an `f32` agent with room for 8 neighbours (opaque).
#[repr(C)]
pub struct EtsmcAgentF32N8 {
    /// Not to be read or written: the agent's state, laid out by the library.
    pub opaque: [u64; ETSMC_AGENT_F32_N8_WORDS],
}

/// Storage for an `f64` agent with room for 4 neighbours (opaque).
#[repr(C)]
pub struct EtsmcAgentF64N4 {
    /// Not to be read or written: the agent's state, laid out by the library.
    pub opaque: [u64; ETSMC_AGENT_F64_N4_WORDS],
}

/// Storage for an `f64` agent with room for 8 neighbours (opaque).
#[repr(C)]
pub struct EtsmcAgentF64N8 {
    /// Not to be read or written: the agent's state, laid out by the library.
    pub opaque: [u64; ETSMC_AGENT_F64_N8_WORDS],
}

/// A trigger rule (`EtsmcConfig*.rule`) and the meaning of its `rule_params`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EtsmcRule {
    /// The paper's eq. (27): `g1, g2, c0, c1, beta`.
    Sinha2017 = 0,
    /// Every `h` seconds: `h`.
    Periodic = 1,
    /// `|s| >= c0`: `c0`.
    Static = 2,
    /// `|eps| >= delta |s| + c0`: `delta, c0`.
    Relative = 3,
    /// `|eps| >= c0 + c1 exp(-beta t)`: `c0, c1, beta`.
    Decaying = 4,
    /// Girard's dynamic trigger: `delta, lambda, theta, eta0`.
    Dynamic = 5,
}

/// The signal a trigger watches (`EtsmcConfig*.signal`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EtsmcSignal {
    /// The tracking error `x - alpha - x0` (pinned agents only).
    Tracking = 0,
    /// The local sliding variable `sigma`.
    Sigma = 1,
}

/// Level or gap of the signal (`EtsmcConfig*.mode`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EtsmcMode {
    /// The signal itself.
    Level = 0,
    /// The signal's change since the last event (required by relative, decaying, dynamic).
    Gap = 1,
}

/// Why the agent sampled (`EtsmcOutput*.reason`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EtsmcReason {
    /// It did not.
    None = 0,
    /// The first sample (`_init`).
    Init = 1,
    /// The rule fired past the dwell time.
    Trigger = 2,
    /// The heartbeat (`max_interval`) forced it.
    Heartbeat = 3,
}

/// The drift `f_i(t, x)` of the agent's own model: writes one value to `f[0]` for the
/// state `x[0]` at time `t`. `user` is the configuration's `user` pointer, unchanged.
pub type EtsmcDrift<T> =
    Option<unsafe extern "C" fn(user: *mut c_void, t: T, x: *const T, f: *mut T)>;

/// An agent's configuration, read once by `_new` (the weights are copied).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct EtsmcConfig<T> {
    /// Reaching-law gain `K > 0`.
    pub k: T,
    /// Reaching-law exponent `tau` in (0, 1).
    pub tau: T,
    /// An `EtsmcRule`.
    pub rule: u32,
    /// The rule's parameters, in the order `EtsmcRule` lists them (the rest unused).
    pub rule_params: [T; 5],
    /// An `EtsmcSignal`.
    pub signal: u32,
    /// An `EtsmcMode`.
    pub mode: u32,
    /// Dwell time, `>= 0` seconds (0: none).
    pub min_interval: T,
    /// Heartbeat, `>= min_interval` seconds (`INFINITY`: none).
    pub max_interval: T,
    /// The leader's weight `b_i >= 0` (0: the agent does not hear the leader).
    pub pin: T,
    /// The formation offset `alpha_i`.
    pub alpha: T,
    /// The tick period in seconds, `> 0`: the agent's time is `tick * dt`.
    pub dt: T,
    /// The in-neighbour weights `a_ij >= 0`, one per slot (`n_weights` of them; may be
    /// NULL when `n_weights` is 0). Their sum is the agent's in-degree.
    pub weights: *const T,
    /// The number of in-neighbours.
    pub n_weights: usize,
    /// The agent's drift (required).
    pub drift: EtsmcDrift<T>,
    /// Passed to `drift` as it is.
    pub user: *mut c_void,
}

/// What an agent sends at an event, and what `_receive` takes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtsmcBroadcast<T> {
    /// `x_i - alpha_i`.
    pub x: T,
    /// `f_i(t, x_i) + u_i`.
    pub v: T,
}

/// The result of `_init` and `_step`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtsmcOutput<T> {
    /// The control to apply until the next event.
    pub u: T,
    /// The local sliding variable.
    pub sigma: T,
    /// `true` when the agent sampled: send `broadcast` to the out-neighbours.
    pub fired: bool,
    /// An `EtsmcReason`.
    pub reason: u32,
    /// The norm of the signal the trigger saw.
    pub signal: T,
    /// The trigger function (the rule fires when `g >= 0`).
    pub g: T,
    /// The threshold inside `g`.
    pub threshold: T,
    /// The broadcast to send (valid when `fired`).
    pub broadcast: EtsmcBroadcast<T>,
}

/// The `f32` configuration.
pub type EtsmcConfigF32 = EtsmcConfig<f32>;
/// The `f64` configuration.
pub type EtsmcConfigF64 = EtsmcConfig<f64>;
/// An `f32` broadcast.
pub type EtsmcBroadcastF32 = EtsmcBroadcast<f32>;
/// An `f64` broadcast.
pub type EtsmcBroadcastF64 = EtsmcBroadcast<f64>;
/// The `f32` output.
pub type EtsmcOutputF32 = EtsmcOutput<f32>;
/// The `f64` output.
pub type EtsmcOutputF64 = EtsmcOutput<f64>;
