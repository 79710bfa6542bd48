//! Links the core's agent into a `no_std`, allocator-free static library.
//!
//! The exported functions build an [`Agent`] and run `init` and `step`, so the hot path
//! is really compiled and linked here; they return a value from the outputs so that
//! nothing is optimized away.
#![no_std]

use core::panic::PanicInfo;

use etsmc_core::{
    Agent, AgentParams, Broadcast, ReachingLaw, Real, SignalKind, SignalMode, TriggerParams,
};

#[panic_handler]
fn panic(_info: &PanicInfo<'_>) -> ! {
    loop {}
}

/// One pinned `f32` agent (m = 1, room for 4 neighbours, 2 used) under the paper's
/// trigger: init at `t = 0`, then `steps` ticks of `dt`. Returns the final control plus
/// the number of events, or NaN if the configuration is rejected.
#[unsafe(no_mangle)]
pub extern "C" fn etsmc_check_f32(x0: f32, dt: f32, steps: u32) -> f32 {
    let Ok(trigger) = TriggerParams::<f32>::sinha2017(0.8, 0.8, 1e-4, 0.2499, 1.0) else {
        return f32::NAN;
    };
    let Ok(law) = ReachingLaw::new(15.0, 0.5) else {
        return f32::NAN;
    };
    let Ok(params) = AgentParams::new(law, trigger, 1.0, [0.0], dt) else {
        return f32::NAN;
    };
    let Ok(mut agent) = Agent::<f32, 1, 4>::new(params, &[1.0, 1.0]) else {
        return f32::NAN;
    };
    let drift = |t: f32, x: &[f32], out: &mut [f32]| out[0] = 0.1 * sin(x[0]) + t;
    let wired = agent.observe_leader([0.0], [0.0]).and_then(|()| {
        agent.receive(0, &Broadcast { x: [1.0], v: [0.0] })?;
        agent.receive(
            1,
            &Broadcast {
                x: [-1.0],
                v: [0.5],
            },
        )
    });
    let mut x = [x0];
    let (Ok(()), Ok(mut out)) = (wired, agent.init(0, &x, &[0.0], &drift)) else {
        return f32::NAN;
    };
    let mut events = 1u32;
    for k in 1..=steps {
        let t = k as f32 * dt;
        let xdot = [0.1 * sin(x[0]) + t + out.u[0]];
        x[0] += dt * xdot[0];
        let Ok(next) = agent.step(u64::from(k), &x, &xdot, &drift) else {
            return f32::NAN;
        };
        out = next;
        events += u32::from(out.decision.fired);
    }
    out.u[0] + out.sigma[0] + events as f32
}

/// One `f64` agent with m = 2 (room for 4 neighbours, 3 used, not pinned) under the
/// dynamic trigger on the sliding variable. Returns a sum of the final outputs.
#[unsafe(no_mangle)]
pub extern "C" fn etsmc_check_f64(x0: f64, x1: f64, dt: f64, steps: u32) -> f64 {
    let trigger = TriggerParams::<f64>::dynamic(0.5, 2.0, 1.0, 0.0)
        .and_then(|p| p.with_signal(SignalKind::Sigma, SignalMode::Gap))
        .and_then(|p| p.with_max_interval(0.1));
    let Ok(trigger) = trigger else {
        return f64::NAN;
    };
    let Ok(law) = ReachingLaw::new(2.0, 0.5) else {
        return f64::NAN;
    };
    let Ok(params) = AgentParams::new(law, trigger, 0.0, [1.0, -1.0], dt) else {
        return f64::NAN;
    };
    let Ok(mut agent) = Agent::<f64, 2, 4>::new(params, &[0.5, 0.5, 0.5]) else {
        return f64::NAN;
    };
    let drift = |_t: f64, x: &[f64], out: &mut [f64]| {
        out[0] = -x[1];
        out[1] = x[0];
    };
    for slot in 0..3 {
        let s = slot as f64;
        let b = Broadcast {
            x: [s, -s],
            v: [0.0, 0.0],
        };
        if agent.receive(slot, &b).is_err() {
            return f64::NAN;
        }
    }
    let mut x = [x0, x1];
    let Ok(mut out) = agent.init(0, &x, &[0.0, 0.0], &drift) else {
        return f64::NAN;
    };
    for k in 1..=steps {
        let xdot = [-x[1] + out.u[0], x[0] + out.u[1]];
        x[0] += dt * xdot[0];
        x[1] += dt * xdot[1];
        let Ok(next) = agent.step(u64::from(k), &x, &xdot, &drift) else {
            return f64::NAN;
        };
        out = next;
    }
    out.u[0] + out.u[1] + out.sigma[0] + out.decision.g
}

/// `sin` through the core's `Real` (nalgebra's `libm` backend without std).
fn sin<T: Real>(x: T) -> T {
    x.sin()
}
