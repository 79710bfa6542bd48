//! Every failure of every function has its status, and leaves no agent behind.

use core::ffi::{CStr, c_char};
use core::ptr;

use etsmc_core::Real;

use super::{F32_N4, F32_N8, F64_N4, F64_N8, Variant, c_configs, lit};
use crate::*;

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
