//! Tests of the C ABI from Rust: the storage sizes, every status, the numbers of
//! `etsmc_core::Agent` bit for bit, exact long-run time, and the header against cbindgen.

use core::ffi::{CStr, c_char, c_void};
use core::ptr;
use std::vec::Vec;

use etsmc_core::{Broadcast, Real};

use super::*;
use crate::glue::Slot;

#[path = "../examples/firmware.rs"]
mod firmware;

use firmware::{CoreFollower, Follower};

#[test]
#[cfg(target_pointer_width = "64")]
fn storage_is_exact_on_the_host() {
    // On 32-bit targets the Slot is smaller (pointers), which the compile-time check allows.
    assert_eq!(size_of::<Slot<f32, 4>>(), ETSMC_AGENT_F32_N4_SIZE);
    assert_eq!(size_of::<Slot<f32, 8>>(), ETSMC_AGENT_F32_N8_SIZE);
    assert_eq!(size_of::<Slot<f64, 4>>(), ETSMC_AGENT_F64_N4_SIZE);
    assert_eq!(size_of::<Slot<f64, 8>>(), ETSMC_AGENT_F64_N8_SIZE);
    assert_eq!(size_of::<EtsmcAgentF32N4>(), ETSMC_AGENT_F32_N4_SIZE);
    assert_eq!(size_of::<EtsmcAgentF64N8>(), ETSMC_AGENT_F64_N8_SIZE);
    assert_eq!(align_of::<EtsmcAgentF32N4>(), ETSMC_AGENT_ALIGN);
    assert_eq!(align_of::<Slot<f32, 4>>(), ETSMC_AGENT_ALIGN);
}

/// One variant's functions, so that a test runs on each.
struct Variant<S, T> {
    new: unsafe extern "C" fn(
        *mut S,
        usize,
        *const EtsmcConfig<T>,
        *mut c_char,
        usize,
    ) -> EtsmcStatus,
    receive: unsafe extern "C" fn(*mut S, usize, *const EtsmcBroadcast<T>) -> EtsmcStatus,
    observe_leader: unsafe extern "C" fn(*mut S, T, T) -> EtsmcStatus,
    init: unsafe extern "C" fn(*mut S, u64, T, T, *mut EtsmcOutput<T>) -> EtsmcStatus,
    step: unsafe extern "C" fn(*mut S, u64, T, T, *mut EtsmcOutput<T>) -> EtsmcStatus,
    control: unsafe extern "C" fn(*const S, *mut T) -> EtsmcStatus,
}

const F32_N4: Variant<EtsmcAgentF32N4, f32> = Variant {
    new: etsmc_f32_n4_new,
    receive: etsmc_f32_n4_receive,
    observe_leader: etsmc_f32_n4_observe_leader,
    init: etsmc_f32_n4_init,
    step: etsmc_f32_n4_step,
    control: etsmc_f32_n4_control,
};
const F32_N8: Variant<EtsmcAgentF32N8, f32> = Variant {
    new: etsmc_f32_n8_new,
    receive: etsmc_f32_n8_receive,
    observe_leader: etsmc_f32_n8_observe_leader,
    init: etsmc_f32_n8_init,
    step: etsmc_f32_n8_step,
    control: etsmc_f32_n8_control,
};
const F64_N4: Variant<EtsmcAgentF64N4, f64> = Variant {
    new: etsmc_f64_n4_new,
    receive: etsmc_f64_n4_receive,
    observe_leader: etsmc_f64_n4_observe_leader,
    init: etsmc_f64_n4_init,
    step: etsmc_f64_n4_step,
    control: etsmc_f64_n4_control,
};
const F64_N8: Variant<EtsmcAgentF64N8, f64> = Variant {
    new: etsmc_f64_n8_new,
    receive: etsmc_f64_n8_receive,
    observe_leader: etsmc_f64_n8_observe_leader,
    init: etsmc_f64_n8_init,
    step: etsmc_f64_n8_step,
    control: etsmc_f64_n8_control,
};

unsafe extern "C" fn drift1<T: Real>(_user: *mut c_void, _t: T, x: *const T, f: *mut T) {
    // SAFETY: the library hands one readable x and one writable f.
    unsafe { *f = firmware::f1(*x) }
}

unsafe extern "C" fn drift2<T: Real>(_user: *mut c_void, _t: T, x: *const T, f: *mut T) {
    // SAFETY: as drift1.
    unsafe { *f = firmware::f2(*x) }
}

fn lit<T: Real>(x: f64) -> T {
    T::lit(x)
}

/// The scenario's configurations in the C form (the values of `firmware::configs`).
fn c_configs<T: Real>(weight: &T) -> [EtsmcConfig<T>; 2] {
    let base = EtsmcConfig {
        k: lit(2.0),
        tau: lit(0.5),
        rule: EtsmcRule::Static as u32,
        rule_params: [lit(1.0 / 64.0), T::zero(), T::zero(), T::zero(), T::zero()],
        signal: EtsmcSignal::Tracking as u32,
        mode: EtsmcMode::Gap as u32,
        min_interval: lit(1.0 / 128.0),
        max_interval: T::one() / T::zero(),
        pin: T::one(),
        alpha: T::zero(),
        dt: lit(1.0 / 1024.0),
        weights: ptr::null(),
        n_weights: 0,
        drift: Some(drift1::<T>),
        user: ptr::null_mut(),
    };
    let second = EtsmcConfig {
        k: lit(1.5),
        tau: lit(0.75),
        rule: EtsmcRule::Sinha2017 as u32,
        rule_params: [
            lit(0.75),
            lit(1.0 / 16.0),
            lit(1.0 / 1024.0),
            lit(0.25),
            T::one(),
        ],
        signal: EtsmcSignal::Sigma as u32,
        mode: EtsmcMode::Gap as u32,
        min_interval: T::zero(),
        max_interval: lit(0.25),
        pin: T::zero(),
        alpha: lit(0.5),
        weights: weight,
        n_weights: 1,
        drift: Some(drift2::<T>),
        ..base
    };
    [base, second]
}

/// An agent of the C ABI in storage of its own.
struct FfiFollower<S: 'static, T: 'static> {
    variant: &'static Variant<S, T>,
    storage: Box<S>,
}

impl<S, T: Real> FfiFollower<S, T> {
    fn new(variant: &'static Variant<S, T>, config: &EtsmcConfig<T>) -> Self {
        // SAFETY: S is a plain array of u64, for which zero is a value.
        let mut storage: Box<S> = unsafe { Box::new(core::mem::zeroed()) };
        let mut field = [0 as c_char; 32];
        // SAFETY: valid pointers and sizes.
        let st = unsafe {
            (variant.new)(
                &mut *storage,
                size_of::<S>(),
                config,
                field.as_mut_ptr(),
                field.len(),
            )
        };
        assert_eq!(st, EtsmcStatus::Ok);
        Self { variant, storage }
    }
}

impl<S, T: Real> Follower<T> for FfiFollower<S, T> {
    fn receive(&mut self, slot: usize, b: Broadcast<T, 1>) {
        let b = EtsmcBroadcast {
            x: b.x[0],
            v: b.v[0],
        };
        // SAFETY: storage set up by new.
        assert_eq!(
            unsafe { (self.variant.receive)(&mut *self.storage, slot, &b) },
            EtsmcStatus::Ok
        );
    }

    fn observe_leader(&mut self, x0: T, v0: T) {
        // SAFETY: storage set up by new.
        let st = unsafe { (self.variant.observe_leader)(&mut *self.storage, x0, v0) };
        assert_eq!(st, EtsmcStatus::Ok);
    }

    fn tick(&mut self, tick: u64, x: T, xdot: T) -> (T, Option<Broadcast<T, 1>>) {
        let f = if tick == 0 {
            self.variant.init
        } else {
            self.variant.step
        };
        let mut out = core::mem::MaybeUninit::<EtsmcOutput<T>>::uninit();
        // SAFETY: storage set up by new; out is written on success (asserted).
        let out = unsafe {
            assert_eq!(
                f(&mut *self.storage, tick, x, xdot, out.as_mut_ptr()),
                EtsmcStatus::Ok
            );
            out.assume_init()
        };
        let mut u = T::zero();
        // SAFETY: storage set up by new.
        assert_eq!(
            unsafe { (self.variant.control)(&*self.storage, &mut u) },
            EtsmcStatus::Ok
        );
        assert_eq!(u.to_f64().to_bits(), out.u.to_f64().to_bits());
        let b = out.fired.then_some(Broadcast {
            x: [out.broadcast.x],
            v: [out.broadcast.v],
        });
        (out.u, b)
    }
}

fn controls<T: Real, F: Follower<T>>(mut agents: [F; 2]) -> Vec<(u64, u64)> {
    let mut lines = Vec::new();
    firmware::run(&mut agents, |_, u1, u2| {
        lines.push((u1.to_f64().to_bits(), u2.to_f64().to_bits()));
    });
    lines
}

fn ffi_equals_agent<S, T: Real>(variant: &'static Variant<S, T>) {
    let weight = lit::<T>(2.0);
    let [c1, c2] = c_configs(&weight);
    let ffi = controls([
        FfiFollower::new(variant, &c1),
        FfiFollower::new(variant, &c2),
    ]);
    let core = controls(CoreFollower::<T>::pair());
    assert_eq!(ffi.len() as u64, firmware::TICKS + 1);
    // The controls move (not a constant the two could share by accident).
    let distinct: std::collections::BTreeSet<_> = core.iter().collect();
    assert!(
        distinct.len() > 100,
        "{} distinct control pairs",
        distinct.len()
    );
    for (k, (a, b)) in ffi.iter().zip(&core).enumerate() {
        assert_eq!(
            a, b,
            "tick {k}: the C ABI's controls differ from the agent's"
        );
    }
}

#[test]
fn ffi_equals_agent_bit_for_bit() {
    ffi_equals_agent(&F32_N4);
    ffi_equals_agent(&F32_N8);
    ffi_equals_agent(&F64_N4);
    ffi_equals_agent(&F64_N8);
}

fn field_of(buf: &[c_char]) -> &str {
    // SAFETY: write_field NUL-terminates within the buffer.
    unsafe { CStr::from_ptr(buf.as_ptr()) }.to_str().unwrap()
}

/// Every status `_new` and the per-tick functions return, on one variant.
fn statuses<S, T: Real>(v: &'static Variant<S, T>) {
    use EtsmcStatus as St;
    let weight = lit::<T>(2.0);
    let [pinned, follower] = c_configs(&weight);
    // Storage with room for an offset of 4 bytes (misaligned) behind an aligned start.
    let mut buf = vec![0u64; size_of::<S>() / 8 + 1];
    let base = buf.as_mut_ptr().cast::<S>();
    let mut field = [0 as c_char; 32];
    let fl = field.len();
    // SAFETY (the whole block): every pointer is NULL, or valid for the sizes passed.
    unsafe {
        let new = |cfg: &EtsmcConfig<T>, field: *mut c_char| {
            (v.new)(base, size_of::<S>(), cfg, field, fl)
        };
        assert_eq!(
            (v.new)(ptr::null_mut(), size_of::<S>(), &pinned, ptr::null_mut(), 0),
            St::NullPointer
        );
        assert_eq!(
            (v.new)(base, size_of::<S>(), ptr::null(), ptr::null_mut(), 0),
            St::NullPointer
        );
        let misaligned = base.cast::<u8>().add(4).cast::<S>();
        assert_eq!(
            (v.new)(misaligned, size_of::<S>(), &pinned, ptr::null_mut(), 0),
            St::Misaligned
        );
        assert_eq!(
            (v.new)(base, size_of::<S>() - 1, &pinned, ptr::null_mut(), 0),
            St::StorageTooSmall
        );
        let no_drift = EtsmcConfig {
            drift: None,
            ..pinned
        };
        assert_eq!(new(&no_drift, ptr::null_mut()), St::NullPointer);
        let no_weights = EtsmcConfig {
            weights: ptr::null(),
            ..follower
        };
        assert_eq!(new(&no_weights, ptr::null_mut()), St::NullPointer);
        let nine = [T::one(); 9];
        let too_many = EtsmcConfig {
            weights: nine.as_ptr(),
            n_weights: 9,
            ..follower
        };
        assert_eq!(new(&too_many, ptr::null_mut()), St::Capacity);
        // Bad parameters name their field (cut to the buffer, NUL-terminated).
        let bad: [(EtsmcConfig<T>, &str); 10] = [
            (
                EtsmcConfig {
                    k: -T::one(),
                    ..pinned
                },
                "K",
            ),
            (
                EtsmcConfig {
                    tau: T::one(),
                    ..pinned
                },
                "tau",
            ),
            (EtsmcConfig { rule: 6, ..pinned }, "rule"),
            (
                EtsmcConfig {
                    signal: 2,
                    ..pinned
                },
                "signal",
            ),
            (EtsmcConfig { mode: 2, ..pinned }, "mode"),
            (
                EtsmcConfig {
                    rule_params: [-T::one(); 5],
                    ..pinned
                },
                "c0",
            ),
            (
                EtsmcConfig {
                    dt: T::zero(),
                    ..pinned
                },
                "dt",
            ),
            (
                EtsmcConfig {
                    alpha: T::zero() / T::zero(),
                    ..pinned
                },
                "offset",
            ),
            (
                EtsmcConfig {
                    max_interval: lit(1.0 / 256.0),
                    ..pinned
                },
                "min_interval",
            ),
            (
                EtsmcConfig {
                    pin: T::zero(),
                    ..pinned
                },
                "pinning",
            ),
        ];
        for (cfg, want) in &bad {
            field = [0; 32];
            assert_eq!(new(cfg, field.as_mut_ptr()), St::BadParameter, "{want}");
            assert_eq!(field_of(&field), *want);
        }
        let mut short = [0x55 as c_char; 3];
        let cfg = EtsmcConfig {
            min_interval: -T::one(),
            ..pinned
        };
        assert_eq!(
            (v.new)(base, size_of::<S>(), &cfg, short.as_mut_ptr(), 3),
            St::BadParameter
        );
        assert_eq!(field_of(&short), "mi");

        // A failed _new leaves no agent: every other call says so.
        let mut out = core::mem::MaybeUninit::<EtsmcOutput<T>>::uninit();
        let b = EtsmcBroadcast {
            x: T::one(),
            v: T::zero(),
        };
        let mut u = T::zero();
        assert_eq!(
            (v.init)(base, 0, T::one(), T::zero(), out.as_mut_ptr()),
            St::NotInitialized
        );
        assert_eq!((v.receive)(base, 0, &b), St::NotInitialized);
        assert_eq!(
            (v.observe_leader)(base, T::zero(), T::zero()),
            St::NotInitialized
        );
        assert_eq!((v.control)(base, &mut u), St::NotInitialized);
        assert_eq!(
            (v.step)(ptr::null_mut(), 1, T::one(), T::zero(), out.as_mut_ptr()),
            St::NullPointer
        );
        assert_eq!(
            (v.step)(misaligned, 1, T::one(), T::zero(), out.as_mut_ptr()),
            St::Misaligned
        );

        // The unpinned follower: one neighbour slot, never reads the leader.
        assert_eq!(new(&follower, ptr::null_mut()), St::Ok);
        assert_eq!((v.receive)(base, 1, &b), St::BadSlot);
        assert_eq!((v.receive)(base, 0, ptr::null()), St::NullPointer);
        assert_eq!((v.receive)(base, 0, &b), St::Ok);
        assert_eq!(
            (v.observe_leader)(base, T::zero(), T::zero()),
            St::NotPinned
        );
        assert_eq!(
            (v.step)(base, 1, T::one(), T::zero(), out.as_mut_ptr()),
            St::NotStarted
        );
        assert_eq!(
            (v.init)(base, 5, T::one(), T::zero(), ptr::null_mut()),
            St::NullPointer
        );
        assert_eq!((v.control)(base, ptr::null_mut()), St::NullPointer);
        assert_eq!(
            (v.init)(base, 5, T::one(), T::zero(), out.as_mut_ptr()),
            St::Ok
        );
        assert_eq!(out.assume_init().reason, EtsmcReason::Init as u32);
        assert_eq!(
            (v.step)(base, 5, T::one(), T::zero(), out.as_mut_ptr()),
            St::TickNotAdvancing
        );
        assert_eq!(
            (v.step)(base, 7, T::one(), T::zero(), out.as_mut_ptr()),
            St::Ok
        );

        // The pinned one must see the leader before it samples.
        assert_eq!(new(&pinned, ptr::null_mut()), St::Ok);
        assert_eq!(
            (v.init)(base, 0, T::one(), T::zero(), out.as_mut_ptr()),
            St::LeaderMissing
        );
        assert_eq!((v.observe_leader)(base, T::zero(), T::zero()), St::Ok);
        assert_eq!(
            (v.init)(base, 0, T::one(), T::zero(), out.as_mut_ptr()),
            St::Ok
        );
    }
}

#[test]
fn every_failure_has_its_status() {
    statuses(&F32_N4);
    statuses(&F32_N8);
    statuses(&F64_N4);
    statuses(&F64_N8);
}

#[test]
fn one_variants_storage_is_not_anothers() {
    let weight = 2.0f32;
    let [cfg, _] = c_configs(&weight);
    let mut s4: EtsmcAgentF32N4 = EtsmcAgentF32N4 {
        opaque: [0; ETSMC_AGENT_F32_N4_SIZE / 8],
    };
    let mut out = core::mem::MaybeUninit::<EtsmcOutputF32>::uninit();
    // SAFETY: valid pointers; the n8 functions get storage at least as large as an n4's
    // tag (the first field), and the tag check stops them there.
    unsafe {
        assert_eq!(
            etsmc_f32_n4_new(
                &mut s4,
                size_of::<EtsmcAgentF32N4>(),
                &cfg,
                ptr::null_mut(),
                0
            ),
            EtsmcStatus::Ok
        );
        let as_n8 = (&mut s4 as *mut EtsmcAgentF32N4).cast::<EtsmcAgentF32N8>();
        assert_eq!(
            etsmc_f32_n8_observe_leader(as_n8, 0.0, 0.0),
            EtsmcStatus::NotInitialized
        );
        let as_f64 = (&mut s4 as *mut EtsmcAgentF32N4).cast::<EtsmcAgentF64N4>();
        assert_eq!(
            etsmc_f64_n4_init(as_f64, 0, 1.0, 0.0, out.as_mut_ptr().cast()),
            EtsmcStatus::NotInitialized
        );
    }
}

#[test]
fn status_messages() {
    for s in EtsmcStatus::ALL {
        // SAFETY: the function returns a static NUL-terminated string.
        let m = unsafe { CStr::from_ptr(etsmc_status_message(s as i32)) };
        assert!(!m.is_empty(), "{s:?}");
        assert_eq!(s.message(), m);
    }
    let codes: Vec<i32> = EtsmcStatus::ALL.iter().map(|s| *s as i32).collect();
    assert_eq!(codes, (0..12).collect::<Vec<_>>());
    // SAFETY: as above.
    let unknown = unsafe { CStr::from_ptr(etsmc_status_message(99)) };
    assert_eq!(unknown, c"unknown status");
}

#[test]
fn periodic_fires_1e7_times_in_1e5_seconds() {
    // periodic(0.01) at 1 kHz for 1e5 s = 1e8 ticks through the C ABI: exactly one event
    // every 10 ticks, 1e7 after the initial sample, in f32 and in f64. (Fast in release,
    // as .ci/run runs this crate's tests; a debug build takes about a minute.)
    fn count<S, T: Real>(v: &'static Variant<S, T>) -> u64 {
        let weight = T::one();
        let [_, base] = c_configs(&weight);
        let cfg = EtsmcConfig {
            rule: EtsmcRule::Periodic as u32,
            rule_params: [lit(0.01), T::zero(), T::zero(), T::zero(), T::zero()],
            mode: EtsmcMode::Level as u32,
            max_interval: T::one() / T::zero(),
            dt: lit(0.001),
            ..base
        };
        let mut agent = FfiFollower::new(v, &cfg);
        let mut out = core::mem::MaybeUninit::<EtsmcOutput<T>>::uninit();
        let p = &mut *agent.storage;
        let mut events = 0u64;
        // SAFETY: storage set up by new; out written by every successful call.
        unsafe {
            assert_eq!(
                (v.init)(p, 0, T::one(), T::zero(), out.as_mut_ptr()),
                EtsmcStatus::Ok
            );
            for tick in 1..=100_000_000u64 {
                let st = (v.step)(p, tick, T::one(), T::zero(), out.as_mut_ptr());
                debug_assert_eq!(st, EtsmcStatus::Ok);
                let o = out.assume_init_ref();
                if o.fired {
                    assert_eq!(tick % 10, 0, "fired at tick {tick}");
                    events += 1;
                }
            }
        }
        events
    }
    assert_eq!(count(&F32_N4), 10_000_000, "f32");
    assert_eq!(count(&F64_N4), 10_000_000, "f64");
}

#[test]
fn header_is_current() {
    // The header cbindgen makes of this crate now, against the one checked in.
    // ETSMC_WRITE_HEADER=1 writes it instead (after a change to the C interface).
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).unwrap();
    let mut builder = cbindgen::Builder::new().with_config(config);
    for file in ["lib.rs", "abi.rs", "status.rs", "f32.rs", "f64.rs"] {
        builder = builder.with_src(format!("{dir}/src/{file}"));
    }
    let mut generated = Vec::new();
    builder.generate().unwrap().write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = format!("{dir}/include/etsmc.h");
    if std::env::var_os("ETSMC_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/etsmc.h is stale: regenerate it with ETSMC_WRITE_HEADER=1 cargo test --release --manifest-path crates/etsmc-ffi/Cargo.toml header"
    );
}
