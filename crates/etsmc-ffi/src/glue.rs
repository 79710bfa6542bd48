//! The C functions' bodies, generic in the scalar `T`, the capacity `N` and the storage
//! type `S`; `f32.rs` and `f64.rs` export one instance per variant.
//!
//! Every pointer is checked (NULL, alignment, the tag `_new` leaves) before it is used,
//! and every refusal leaves the agent as it was.

use core::ffi::{c_char, c_void};
use core::mem::{align_of, size_of};
use core::ptr;

use etsmc_core::{
    Agent, AgentError, AgentOutput, AgentParams, Broadcast, ConfigError, ReachingLaw, Real, Reason,
    SignalKind, SignalMode, TriggerParams,
};

use crate::abi::{
    ETSMC_AGENT_ALIGN, EtsmcBroadcast, EtsmcConfig, EtsmcMode, EtsmcOutput, EtsmcReason, EtsmcRule,
    EtsmcSignal,
};
use crate::status::EtsmcStatus;

/// The drift callback, not NULL.
type Drift<T> = unsafe extern "C" fn(user: *mut c_void, t: T, x: *const T, f: *mut T);

/// What the caller's storage holds once `_new` succeeded.
pub(crate) struct Slot<T, const N: usize> {
    tag: u32,
    drift: Drift<T>,
    user: *mut c_void,
    agent: Agent<T, 1, N>,
}

impl<T, const N: usize> Slot<T, N> {
    /// "ETSM" marked with the variant, so that one variant's storage is not taken for
    /// another's.
    const TAG: u32 = 0x4554_534d ^ (((size_of::<T>() as u32) << 8) | N as u32);
}

/// Checked when a variant is instantiated: its storage type holds a `Slot` (this target's
/// layout) and is aligned as the header says.
struct Fits<S, T, const N: usize>(S, T);

impl<S, T, const N: usize> Fits<S, T, N> {
    const OK: () = assert!(
        size_of::<Slot<T, N>>() <= size_of::<S>()
            && align_of::<Slot<T, N>>() <= ETSMC_AGENT_ALIGN
            && align_of::<S>() <= ETSMC_AGENT_ALIGN
    );
}

fn aligned<S>(p: *const S) -> bool {
    (p as usize).is_multiple_of(ETSMC_AGENT_ALIGN)
}

/// The agent in `storage`, after the checks.
///
/// # Safety
/// `storage` is NULL or points to `size_of::<S>()` bytes the caller owns and nobody else
/// uses during the call.
unsafe fn slot<'a, S, T, const N: usize>(
    storage: *mut S,
) -> Result<&'a mut Slot<T, N>, EtsmcStatus> {
    let () = Fits::<S, T, N>::OK;
    if storage.is_null() {
        return Err(EtsmcStatus::NullPointer);
    }
    if !aligned(storage) {
        return Err(EtsmcStatus::Misaligned);
    }
    let slot = storage.cast::<Slot<T, N>>();
    // SAFETY: the storage is large enough and aligned for a Slot (checked above and by
    // Fits); its first field is read alone, and the rest only once the tag says `_new`
    // wrote a Slot there.
    unsafe {
        if ptr::addr_of!((*slot).tag).read() != Slot::<T, N>::TAG {
            return Err(EtsmcStatus::NotInitialized);
        }
        Ok(&mut *slot)
    }
}

/// Copies `field` (NUL-terminated, cut to fit) into the caller's buffer, if any.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
unsafe fn write_field(buf: *mut c_char, len: usize, field: &str) {
    if buf.is_null() || len == 0 {
        return;
    }
    let n = field.len().min(len - 1);
    // SAFETY: n + 1 <= len bytes of the caller's buffer; the source is a &str.
    unsafe {
        ptr::copy_nonoverlapping(field.as_ptr().cast::<c_char>(), buf, n);
        buf.add(n).write(0);
    }
}

fn trigger<T: Real>(cfg: &EtsmcConfig<T>) -> Result<TriggerParams<T>, ConfigError> {
    let [p0, p1, p2, p3, p4] = cfg.rule_params;
    let bad = |field| ConfigError::Inconsistent {
        field,
        reason: "not one of the codes the header lists",
    };
    let rule = match cfg.rule {
        r if r == EtsmcRule::Sinha2017 as u32 => TriggerParams::sinha2017(p0, p1, p2, p3, p4),
        r if r == EtsmcRule::Periodic as u32 => TriggerParams::periodic(p0),
        r if r == EtsmcRule::Static as u32 => TriggerParams::static_threshold(p0),
        r if r == EtsmcRule::Relative as u32 => TriggerParams::relative(p0, p1),
        r if r == EtsmcRule::Decaying as u32 => TriggerParams::decaying(p0, p1, p2),
        r if r == EtsmcRule::Dynamic as u32 => TriggerParams::dynamic(p0, p1, p2, p3),
        _ => Err(bad("rule")),
    }?;
    let signal = match cfg.signal {
        s if s == EtsmcSignal::Tracking as u32 => SignalKind::Tracking,
        s if s == EtsmcSignal::Sigma as u32 => SignalKind::Sigma,
        _ => return Err(bad("signal")),
    };
    let mode = match cfg.mode {
        m if m == EtsmcMode::Level as u32 => SignalMode::Level,
        m if m == EtsmcMode::Gap as u32 => SignalMode::Gap,
        _ => return Err(bad("mode")),
    };
    rule.with_signal(signal, mode)?
        .with_max_interval(cfg.max_interval)?
        .with_min_interval(cfg.min_interval)
}

fn agent<T: Real, const N: usize>(
    cfg: &EtsmcConfig<T>,
    weights: &[T],
) -> Result<Agent<T, 1, N>, ConfigError> {
    let reaching = ReachingLaw::new(cfg.k, cfg.tau)?;
    let params = AgentParams::new(reaching, trigger(cfg)?, cfg.pin, [cfg.alpha], cfg.dt)?;
    Agent::new(params, weights)
}

/// `_new`: checks the storage and the configuration and writes an agent into the storage.
///
/// # Safety
/// `storage` is NULL or points to `size` bytes the caller owns; `config` is NULL or points
/// to a configuration whose `weights` are NULL or hold `n_weights` values; `error_field` is
/// NULL or points to `error_field_len` writable bytes.
pub(crate) unsafe fn new<S, T: Real, const N: usize>(
    storage: *mut S,
    size: usize,
    config: *const EtsmcConfig<T>,
    error_field: *mut c_char,
    error_field_len: usize,
) -> EtsmcStatus {
    let () = Fits::<S, T, N>::OK;
    if storage.is_null() || config.is_null() {
        return EtsmcStatus::NullPointer;
    }
    if !aligned(storage) {
        return EtsmcStatus::Misaligned;
    }
    if size < size_of::<S>() {
        return EtsmcStatus::StorageTooSmall;
    }
    let slot = storage.cast::<Slot<T, N>>();
    // SAFETY: storage is aligned and at least size_of::<S>() >= size_of::<Slot>() bytes
    // (Fits); the tag is cleared first so that a failed `_new` leaves no agent behind.
    unsafe { ptr::addr_of_mut!((*slot).tag).write(0) };
    // SAFETY: config is not NULL; the caller promises it points to a configuration.
    let cfg = unsafe { &*config };
    let Some(drift) = cfg.drift else {
        return EtsmcStatus::NullPointer;
    };
    if cfg.n_weights > N {
        return EtsmcStatus::Capacity;
    }
    let weights: &[T] = if cfg.n_weights == 0 {
        &[]
    } else if cfg.weights.is_null() {
        return EtsmcStatus::NullPointer;
    } else {
        // SAFETY: not NULL, and the caller promises n_weights (<= N) values there.
        unsafe { core::slice::from_raw_parts(cfg.weights, cfg.n_weights) }
    };
    match agent::<T, N>(cfg, weights) {
        Ok(agent) => {
            let value = Slot {
                tag: Slot::<T, N>::TAG,
                drift,
                user: cfg.user,
                agent,
            };
            // SAFETY: aligned and large enough (above); a plain write of a Copy value.
            unsafe { slot.write(value) };
            EtsmcStatus::Ok
        }
        Err(e) => {
            // SAFETY: the caller's buffer contract.
            unsafe { write_field(error_field, error_field_len, e.field()) };
            match e {
                ConfigError::Capacity { .. } => EtsmcStatus::Capacity,
                _ => EtsmcStatus::BadParameter,
            }
        }
    }
}

fn status(e: AgentError) -> EtsmcStatus {
    match e {
        AgentError::Slot { .. } => EtsmcStatus::BadSlot,
        AgentError::NotStarted => EtsmcStatus::NotStarted,
        AgentError::TickNotAdvancing { .. } => EtsmcStatus::TickNotAdvancing,
        AgentError::NotPinned => EtsmcStatus::NotPinned,
        AgentError::LeaderMissing => EtsmcStatus::LeaderMissing,
    }
}

fn output<T: Real>(out: &AgentOutput<T, 1>) -> EtsmcOutput<T> {
    let reason = match out.decision.reason {
        Reason::None => EtsmcReason::None,
        Reason::Init => EtsmcReason::Init,
        Reason::Trigger => EtsmcReason::Trigger,
        Reason::Heartbeat => EtsmcReason::Heartbeat,
        // Only the located harness logs it (a Zeno follower's first event under its
        // imposed dwell time, where its rule fired); an agent never decides it.
        Reason::Zeno => EtsmcReason::Trigger,
    };
    let b = out.broadcast.unwrap_or(Broadcast {
        x: [T::zero()],
        v: [T::zero()],
    });
    EtsmcOutput {
        u: out.u[0],
        sigma: out.sigma[0],
        fired: out.decision.fired,
        reason: reason as u32,
        signal: out.decision.signal,
        g: out.decision.g,
        threshold: out.decision.threshold,
        broadcast: EtsmcBroadcast {
            x: b.x[0],
            v: b.v[0],
        },
    }
}

/// `_receive`.
///
/// # Safety
/// `storage` as for [`new`]; `broadcast` is NULL or points to a broadcast.
pub(crate) unsafe fn receive<S, T: Real, const N: usize>(
    storage: *mut S,
    slot_index: usize,
    broadcast: *const EtsmcBroadcast<T>,
) -> EtsmcStatus {
    if broadcast.is_null() {
        return EtsmcStatus::NullPointer;
    }
    // SAFETY: the caller's contract; checked by `slot`.
    let s = match unsafe { slot::<S, T, N>(storage) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    // SAFETY: not NULL; the caller promises a broadcast.
    let b = unsafe { &*broadcast };
    let b = Broadcast { x: [b.x], v: [b.v] };
    match s.agent.receive(slot_index, &b) {
        Ok(()) => EtsmcStatus::Ok,
        Err(e) => status(e),
    }
}

/// `_observe_leader`.
///
/// # Safety
/// `storage` as for [`new`].
pub(crate) unsafe fn observe_leader<S, T: Real, const N: usize>(
    storage: *mut S,
    x0: T,
    v0: T,
) -> EtsmcStatus {
    // SAFETY: the caller's contract; checked by `slot`.
    match unsafe { slot::<S, T, N>(storage) } {
        Ok(s) => match s.agent.observe_leader([x0], [v0]) {
            Ok(()) => EtsmcStatus::Ok,
            Err(e) => status(e),
        },
        Err(e) => e,
    }
}

/// `_init` (`first`) and `_step`.
///
/// # Safety
/// `storage` as for [`new`]; `out` is NULL or points to writable output; the drift
/// callback does not call the library on the same agent.
pub(crate) unsafe fn tick<S, T: Real, const N: usize>(
    storage: *mut S,
    first: bool,
    tick: u64,
    x: T,
    xdot: T,
    out: *mut EtsmcOutput<T>,
) -> EtsmcStatus {
    if out.is_null() {
        return EtsmcStatus::NullPointer;
    }
    // SAFETY: the caller's contract; checked by `slot`.
    let s = match unsafe { slot::<S, T, N>(storage) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    let (drift, user) = (s.drift, s.user);
    let dynamics = move |t: T, x: &[T], f: &mut [T]| {
        // SAFETY: the callback was not NULL at `_new`; x and f are the agent's arrays of
        // m = 1 values, as the header documents.
        unsafe { drift(user, t, x.as_ptr(), f.as_mut_ptr()) }
    };
    let result = if first {
        s.agent.init(tick, &[x], &[xdot], &dynamics)
    } else {
        s.agent.step(tick, &[x], &[xdot], &dynamics)
    };
    match result {
        Ok(o) => {
            // SAFETY: not NULL; the caller promises writable output.
            unsafe { out.write(output(&o)) };
            EtsmcStatus::Ok
        }
        Err(e) => status(e),
    }
}

/// `_control`.
///
/// # Safety
/// `storage` as for [`new`]; `u` is NULL or points to one writable value.
pub(crate) unsafe fn control<S, T: Real, const N: usize>(
    storage: *const S,
    u: *mut T,
) -> EtsmcStatus {
    if u.is_null() {
        return EtsmcStatus::NullPointer;
    }
    // SAFETY: the caller's contract; only read here.
    match unsafe { slot::<S, T, N>(storage.cast_mut()) } {
        Ok(s) => {
            // SAFETY: not NULL; the caller promises one writable value.
            unsafe { u.write(s.agent.control()[0]) };
            EtsmcStatus::Ok
        }
        Err(e) => e,
    }
}
