//! Status codes: every failure of every function has one.

/// What a function of the library did. `ETSMC_STATUS_OK` (0) is success; every other value
/// names the reason of a refusal, after which the agent is unchanged.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EtsmcStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument (or the configuration's `drift`) was NULL.
    NullPointer = 1,
    /// The storage is not aligned to `ETSMC_AGENT_ALIGN`.
    Misaligned = 2,
    /// The storage is smaller than the variant's `ETSMC_AGENT_*_SIZE`.
    StorageTooSmall = 3,
    /// The storage was not set up by this variant's `_new` (or its `_new` failed).
    NotInitialized = 4,
    /// A configuration value is out of range, not finite or inconsistent; its field is
    /// written to the caller's `error_field` buffer.
    BadParameter = 5,
    /// More neighbour weights than the variant has room for.
    Capacity = 6,
    /// `_receive` named a slot beyond the agent's neighbours.
    BadSlot = 7,
    /// `_step` before `_init`.
    NotStarted = 8,
    /// `_step` at a tick that is not after the previous `_init` or `_step`.
    TickNotAdvancing = 9,
    /// `_observe_leader` on an agent that is not pinned (`pin = 0`).
    NotPinned = 10,
    /// `_init` or `_step` of a pinned agent before its first `_observe_leader`.
    LeaderMissing = 11,
}

impl EtsmcStatus {
    /// Every status, in the order of their codes.
    pub(crate) const ALL: [EtsmcStatus; 12] = [
        EtsmcStatus::Ok,
        EtsmcStatus::NullPointer,
        EtsmcStatus::Misaligned,
        EtsmcStatus::StorageTooSmall,
        EtsmcStatus::NotInitialized,
        EtsmcStatus::BadParameter,
        EtsmcStatus::Capacity,
        EtsmcStatus::BadSlot,
        EtsmcStatus::NotStarted,
        EtsmcStatus::TickNotAdvancing,
        EtsmcStatus::NotPinned,
        EtsmcStatus::LeaderMissing,
    ];

    /// The status's meaning in a few words, NUL-terminated.
    pub fn message(self) -> &'static core::ffi::CStr {
        match self {
            EtsmcStatus::Ok => c"ok",
            EtsmcStatus::NullPointer => c"a pointer argument is NULL",
            EtsmcStatus::Misaligned => c"the storage is not aligned to ETSMC_AGENT_ALIGN",
            EtsmcStatus::StorageTooSmall => c"the storage is smaller than ETSMC_AGENT_*_SIZE",
            EtsmcStatus::NotInitialized => c"the storage holds no agent of this variant",
            EtsmcStatus::BadParameter => c"a configuration value is out of range",
            EtsmcStatus::Capacity => c"more neighbours than the variant has room for",
            EtsmcStatus::BadSlot => c"the slot is beyond the agent's neighbours",
            EtsmcStatus::NotStarted => c"step before init",
            EtsmcStatus::TickNotAdvancing => c"the tick is not after the previous one",
            EtsmcStatus::NotPinned => c"the agent is not pinned and never reads the leader",
            EtsmcStatus::LeaderMissing => c"a pinned agent stepped before observe_leader",
        }
    }
}

/// The meaning of status code `status` (a NUL-terminated static string; "unknown status"
/// for a code that is not an `EtsmcStatus`).
#[unsafe(no_mangle)]
pub extern "C" fn etsmc_status_message(status: i32) -> *const core::ffi::c_char {
    let known = EtsmcStatus::ALL.iter().find(|s| **s as i32 == status);
    match known {
        Some(s) => s.message().as_ptr(),
        None => c"unknown status".as_ptr(),
    }
}
