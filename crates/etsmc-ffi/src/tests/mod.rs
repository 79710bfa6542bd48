//! Tests of the C ABI from Rust: the storage sizes, every status, the numbers of
//! `etsmc_core::Agent` bit for bit, exact long-run time, and the header against cbindgen.

use core::ffi::{c_char, c_void};
use core::ptr;

use etsmc_core::{Broadcast, Real};

use super::*;
use crate::glue::Slot;

#[path = "../../examples/firmware.rs"]
mod firmware;

mod header;
mod numbers;
mod statuses;

use firmware::Follower;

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
pub(super) struct Variant<S, T> {
    pub(super) new: unsafe extern "C" fn(
        *mut S,
        usize,
        *const EtsmcConfig<T>,
        *mut c_char,
        usize,
    ) -> EtsmcStatus,
    pub(super) receive:
        unsafe extern "C" fn(*mut S, usize, *const EtsmcBroadcast<T>) -> EtsmcStatus,
    pub(super) observe_leader: unsafe extern "C" fn(*mut S, T, T) -> EtsmcStatus,
    pub(super) init: unsafe extern "C" fn(*mut S, u64, T, T, *mut EtsmcOutput<T>) -> EtsmcStatus,
    pub(super) step: unsafe extern "C" fn(*mut S, u64, T, T, *mut EtsmcOutput<T>) -> EtsmcStatus,
    pub(super) control: unsafe extern "C" fn(*const S, *mut T) -> EtsmcStatus,
}

pub(super) const F32_N4: Variant<EtsmcAgentF32N4, f32> = Variant {
    new: etsmc_f32_n4_new,
    receive: etsmc_f32_n4_receive,
    observe_leader: etsmc_f32_n4_observe_leader,
    init: etsmc_f32_n4_init,
    step: etsmc_f32_n4_step,
    control: etsmc_f32_n4_control,
};
pub(super) const F32_N8: Variant<EtsmcAgentF32N8, f32> = Variant {
    new: etsmc_f32_n8_new,
    receive: etsmc_f32_n8_receive,
    observe_leader: etsmc_f32_n8_observe_leader,
    init: etsmc_f32_n8_init,
    step: etsmc_f32_n8_step,
    control: etsmc_f32_n8_control,
};
pub(super) const F64_N4: Variant<EtsmcAgentF64N4, f64> = Variant {
    new: etsmc_f64_n4_new,
    receive: etsmc_f64_n4_receive,
    observe_leader: etsmc_f64_n4_observe_leader,
    init: etsmc_f64_n4_init,
    step: etsmc_f64_n4_step,
    control: etsmc_f64_n4_control,
};
pub(super) const F64_N8: Variant<EtsmcAgentF64N8, f64> = Variant {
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

pub(super) fn lit<T: Real>(x: f64) -> T {
    T::lit(x)
}

/// The scenario's configurations in the C form (the values of `firmware::configs`).
pub(super) fn c_configs<T: Real>(weight: &T) -> [EtsmcConfig<T>; 2] {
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
pub(super) struct FfiFollower<S: 'static, T: 'static> {
    variant: &'static Variant<S, T>,
    pub(super) storage: Box<S>,
}

impl<S, T: Real> FfiFollower<S, T> {
    pub(super) fn new(variant: &'static Variant<S, T>, config: &EtsmcConfig<T>) -> Self {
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
