//! The scenario of the C firmware example (`examples/c/` at the repository root), run on
//! `etsmc_core::Agent` directly: prints the same lines, so that `.ci/run` can compare the
//! two bit for bit (`cargo run --release --example firmware > rust.txt`).
//!
//! A leader `x0' = 1 - x0 / 2` and two followers ticked every `dt = 2^-10` s for 4096
//! ticks, integrated by explicit Euler in the main loop: follower 1 (pinned, `x' = -x + u
//! + 1/16`, the disturbance unknown to it) under a static trigger on its tracking gap
//! with a dwell time, follower 2 (hears follower 1 with weight 2, offset 1/2,
//! `x' = x/2 - x^3/8 + u`) under the paper's trigger on the gap of its sliding variable
//! with a heartbeat. A broadcast is delivered after both agents stepped (seen from the
//! next tick on). Every constant is a dyadic rational, exact in `f32`, `f64` and C.
//! Each line: the type, the tick, the bits of `u1` and `u2` in hex.

use etsmc_core::{
    Agent, AgentParams, Broadcast, ReachingLaw, Real, SignalKind, SignalMode, TriggerParams,
};

/// Ticks after the initial one.
pub const TICKS: u64 = 4096;

/// One follower as the scenario drives it: the core's agent or the C ABI's.
pub trait Follower<T> {
    /// Stores the broadcast of the neighbour in `slot`.
    fn receive(&mut self, slot: usize, b: Broadcast<T, 1>);
    /// Stores the leader's state and rate.
    fn observe_leader(&mut self, x0: T, v0: T);
    /// `init` (tick 0) or `step`: the control and the broadcast if it fired.
    fn tick(&mut self, tick: u64, x: T, xdot: T) -> (T, Option<Broadcast<T, 1>>);
}

fn c<T: Real>(x: f64) -> T {
    T::lit(x)
}

/// Follower 1's drift, `-x`.
pub fn f1<T: Real>(x: T) -> T {
    -x
}

/// Follower 2's drift, `x/2 - x^3/8`.
pub fn f2<T: Real>(x: T) -> T {
    c::<T>(0.5) * x - c::<T>(0.125) * x * x * x
}

/// The two agents' parameters and neighbour weight, as the C example configures them.
pub fn configs<T: Real>() -> [(AgentParams<T, 1>, Option<T>); 2] {
    let dt = c::<T>(1.0 / 1024.0);
    let t1 = TriggerParams::static_threshold(c(1.0 / 64.0))
        .and_then(|p| p.with_signal(SignalKind::Tracking, SignalMode::Gap))
        .and_then(|p| p.with_min_interval(c(1.0 / 128.0)))
        .unwrap();
    let t2 = TriggerParams::sinha2017(c(0.75), c(1.0 / 16.0), c(1.0 / 1024.0), c(0.25), c(1.0))
        .and_then(|p| p.with_signal(SignalKind::Sigma, SignalMode::Gap))
        .and_then(|p| p.with_max_interval(c(0.25)))
        .unwrap();
    let r1 = ReachingLaw::new(c(2.0), c(0.5)).unwrap();
    let r2 = ReachingLaw::new(c(1.5), c(0.75)).unwrap();
    [
        (
            AgentParams::new(r1, t1, c(1.0), [c(0.0)], dt).unwrap(),
            None,
        ),
        (
            AgentParams::new(r2, t2, c(0.0), [c(0.5)], dt).unwrap(),
            Some(c(2.0)),
        ),
    ]
}

/// Runs the scenario; `line(tick, u1, u2)` after every tick.
pub fn run<T: Real, F: Follower<T>>(agents: &mut [F; 2], mut line: impl FnMut(u64, T, T)) {
    let dt = c::<T>(1.0 / 1024.0);
    let disturbance = c::<T>(1.0 / 16.0);
    let leader = |x0: T| T::one() - c::<T>(0.5) * x0;
    let (mut x0, mut x1, mut x2) = (T::zero(), c::<T>(2.0), c::<T>(-1.0));
    let (mut u1, mut u2) = (T::zero(), T::zero());
    agents[1].receive(
        0,
        Broadcast {
            x: [x1],
            v: [T::zero()],
        },
    );
    for tick in 0..=TICKS {
        if tick > 0 {
            let v0 = leader(x0);
            x0 += dt * v0;
            x1 += dt * (f1(x1) + u1 + disturbance);
            x2 += dt * (f2(x2) + u2);
        }
        agents[0].observe_leader(x0, leader(x0));
        let (u, b1) = agents[0].tick(tick, x1, f1(x1) + u1 + disturbance);
        u1 = u;
        let (u, _) = agents[1].tick(tick, x2, f2(x2) + u2);
        u2 = u;
        if let Some(b) = b1 {
            agents[1].receive(0, b);
        }
        line(tick, u1, u2);
    }
}

/// The core's agent with the scenario's drift.
pub struct CoreFollower<T: Real> {
    agent: Agent<T, 1, 4>,
    drift: fn(T) -> T,
}

impl<T: Real> CoreFollower<T> {
    /// Both followers of the scenario.
    pub fn pair() -> [Self; 2] {
        let [(p1, w1), (p2, w2)] = configs::<T>();
        [
            Self {
                agent: Agent::new(p1, w1.as_slice()).unwrap(),
                drift: f1::<T>,
            },
            Self {
                agent: Agent::new(p2, w2.as_slice()).unwrap(),
                drift: f2::<T>,
            },
        ]
    }
}

impl<T: Real> Follower<T> for CoreFollower<T> {
    fn receive(&mut self, slot: usize, b: Broadcast<T, 1>) {
        self.agent.receive(slot, &b).unwrap();
    }

    fn observe_leader(&mut self, x0: T, v0: T) {
        self.agent.observe_leader([x0], [v0]).unwrap();
    }

    fn tick(&mut self, tick: u64, x: T, xdot: T) -> (T, Option<Broadcast<T, 1>>) {
        let f = self.drift;
        let drift = move |_t: T, x: &[T], out: &mut [T]| out[0] = f(x[0]);
        let out = if tick == 0 {
            self.agent.init(tick, &[x], &[xdot], &drift)
        } else {
            self.agent.step(tick, &[x], &[xdot], &drift)
        }
        .unwrap();
        (out.u[0], out.broadcast)
    }
}

#[allow(dead_code)]
fn main() {
    run(&mut CoreFollower::<f32>::pair(), |k, u1, u2| {
        println!("f32 {k} {:08x} {:08x}", u1.to_bits(), u2.to_bits());
    });
    run(&mut CoreFollower::<f64>::pair(), |k, u1, u2| {
        println!("f64 {k} {:016x} {:016x}", u1.to_bits(), u2.to_bits());
    });
}
