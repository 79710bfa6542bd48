//! The `f64` variants: room for 4 and 8 neighbours, m = 1. Each function is one call
//! into `glue.rs` (written out so that cbindgen sees it).

use core::ffi::c_char;

use crate::abi::{
    EtsmcAgentF64N4, EtsmcAgentF64N8, EtsmcBroadcastF64, EtsmcConfigF64, EtsmcOutputF64,
};
use crate::glue;
use crate::status::EtsmcStatus;

/// Sets up an `f64` agent with room for 4 neighbours in `storage` (`storage_size` bytes,
/// at least `ETSMC_AGENT_F64_N4_SIZE`, aligned to `ETSMC_AGENT_ALIGN`) from `config`. On
/// `ETSMC_STATUS_BAD_PARAMETER` the offending field's name is written, NUL-terminated, to
/// `error_field` (`error_field_len` bytes; may be NULL).
///
/// # Safety
/// `storage`, `config` (and its `weights`) and `error_field` are NULL or valid for the
/// sizes given.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_new(
    storage: *mut EtsmcAgentF64N4,
    storage_size: usize,
    config: *const EtsmcConfigF64,
    error_field: *mut c_char,
    error_field_len: usize,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::new::<_, f64, 4>(storage, storage_size, config, error_field, error_field_len) }
}

/// Stores the broadcast of the neighbour in `slot` (`0..n_weights`).
///
/// # Safety
/// `agent` and `broadcast` are NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_receive(
    agent: *mut EtsmcAgentF64N4,
    slot: usize,
    broadcast: *const EtsmcBroadcastF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::receive::<_, f64, 4>(agent, slot, broadcast) }
}

/// Stores the leader's state `x0` and nominal velocity `v0` (pinned agents only).
///
/// # Safety
/// `agent` is NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_observe_leader(
    agent: *mut EtsmcAgentF64N4,
    x0: f64,
    v0: f64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::observe_leader::<_, f64, 4>(agent, x0, v0) }
}

/// The first sample at `tick` (always fires): the state `x`, its measured rate `xdot`.
///
/// # Safety
/// `agent` and `out` are NULL or valid; the drift does not call back on this agent.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_init(
    agent: *mut EtsmcAgentF64N4,
    tick: u64,
    x: f64,
    xdot: f64,
    out: *mut EtsmcOutputF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::tick::<_, f64, 4>(agent, true, tick, x, xdot, out) }
}

/// One tick at `tick`, after the previous `_init` or `_step` (ticks may be skipped).
///
/// # Safety
/// `agent` and `out` are NULL or valid; the drift does not call back on this agent.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_step(
    agent: *mut EtsmcAgentF64N4,
    tick: u64,
    x: f64,
    xdot: f64,
    out: *mut EtsmcOutputF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::tick::<_, f64, 4>(agent, false, tick, x, xdot, out) }
}

/// The control held now, in `*u`.
///
/// # Safety
/// `agent` and `u` are NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n4_control(
    agent: *const EtsmcAgentF64N4,
    u: *mut f64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::control::<_, f64, 4>(agent, u) }
}

/// Sets up an `f64` agent with room for 8 neighbours in `storage` (`storage_size` bytes,
/// at least `ETSMC_AGENT_F64_N8_SIZE`, aligned to `ETSMC_AGENT_ALIGN`) from `config`. On
/// `ETSMC_STATUS_BAD_PARAMETER` the offending field's name is written, NUL-terminated, to
/// `error_field` (`error_field_len` bytes; may be NULL).
///
/// # Safety
/// `storage`, `config` (and its `weights`) and `error_field` are NULL or valid for the
/// sizes given.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_new(
    storage: *mut EtsmcAgentF64N8,
    storage_size: usize,
    config: *const EtsmcConfigF64,
    error_field: *mut c_char,
    error_field_len: usize,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::new::<_, f64, 8>(storage, storage_size, config, error_field, error_field_len) }
}

/// Stores the broadcast of the neighbour in `slot` (`0..n_weights`).
///
/// # Safety
/// `agent` and `broadcast` are NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_receive(
    agent: *mut EtsmcAgentF64N8,
    slot: usize,
    broadcast: *const EtsmcBroadcastF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::receive::<_, f64, 8>(agent, slot, broadcast) }
}

/// Stores the leader's state `x0` and nominal velocity `v0` (pinned agents only).
///
/// # Safety
/// `agent` is NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_observe_leader(
    agent: *mut EtsmcAgentF64N8,
    x0: f64,
    v0: f64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::observe_leader::<_, f64, 8>(agent, x0, v0) }
}

/// The first sample at `tick` (always fires): the state `x`, its measured rate `xdot`.
///
/// # Safety
/// `agent` and `out` are NULL or valid; the drift does not call back on this agent.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_init(
    agent: *mut EtsmcAgentF64N8,
    tick: u64,
    x: f64,
    xdot: f64,
    out: *mut EtsmcOutputF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::tick::<_, f64, 8>(agent, true, tick, x, xdot, out) }
}

/// One tick at `tick`, after the previous `_init` or `_step` (ticks may be skipped).
///
/// # Safety
/// `agent` and `out` are NULL or valid; the drift does not call back on this agent.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_step(
    agent: *mut EtsmcAgentF64N8,
    tick: u64,
    x: f64,
    xdot: f64,
    out: *mut EtsmcOutputF64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::tick::<_, f64, 8>(agent, false, tick, x, xdot, out) }
}

/// The control held now, in `*u`.
///
/// # Safety
/// `agent` and `u` are NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn etsmc_f64_n8_control(
    agent: *const EtsmcAgentF64N8,
    u: *mut f64,
) -> EtsmcStatus {
    // SAFETY: the caller's contract, as documented.
    unsafe { glue::control::<_, f64, 8>(agent, u) }
}
