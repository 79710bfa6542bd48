//! The C ABI computes the numbers of `etsmc_core::Agent`, bit for bit, and keeps exact time.

use etsmc_core::Real;

use super::firmware::{self, CoreFollower, Follower};
use super::{F32_N4, F32_N8, F64_N4, F64_N8, FfiFollower, Variant, c_configs, lit};
use crate::*;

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
