//! # etsmc-ffi: the agent for C firmware
//!
//! A `#![no_std]`, allocation-free static library (`libetsmc_ffi.a`) and its header
//! `include/etsmc.h`. One agent of the `local` law with state dimension m = 1, in `f32`
//! or `f64`, with room for 4 or 8 in-neighbours: `etsmc_{f32,f64}_n{4,8}_*`.
//!
//! * The caller owns the storage: `EtsmcAgentF32N4` and its kin are opaque structs of
//!   `ETSMC_AGENT_*_SIZE` bytes aligned to `ETSMC_AGENT_ALIGN`; a byte buffer of that size
//!   and alignment does as well (`_new` checks both).
//! * Every function returns an [`EtsmcStatus`]: null pointers, misaligned or small
//!   storage, storage `_new` has not set up, bad parameters (the field named in the
//!   caller's buffer), more neighbours than room, a slot out of range, calls in the wrong
//!   order. Nothing is ignored silently and nothing panics.
//! * The drift `f_i(t, x)` is a C callback with a `void *user` pointer, given to `_new`.
//! * Time is an integer tick count (`uint64_t`) of the period `dt` of the configuration:
//!   the trigger's intervals are exact on any horizon.
//!
//! The numbers are those of `etsmc_core::Agent`, bit for bit (the `ffi_equals_agent_bit_for_bit`
//! test, and `examples/c` against `examples/firmware.rs` in `.ci/run`).
#![cfg_attr(not(test), no_std)]
#![warn(missing_docs)]

mod abi;
mod f32;
mod f64;
mod glue;
mod status;

#[cfg(test)]
mod tests;

pub use abi::*;
pub use f32::*;
pub use f64::*;
pub use status::*;

/// Halts: the library has no unwinding (`panic = "abort"`) and its code has no panicking
/// path it reaches (every input is checked and answered with a status).
#[cfg(not(test))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}
