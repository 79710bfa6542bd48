//! The microcontroller `Agent`: size, the `local` law (docs/scenario.md, `[controller]`)
//! on one pinned agent and on a two-agent chain (numbers worked out by hand), and its validation.

use etsmc_core::{
    Agent, AgentError, AgentParams, Broadcast, ConfigError, ReachingLaw, Reason, SignalKind,
    SignalMode, TriggerParams,
};

const DT: f64 = 0.1;
const TOL: f64 = 1e-12;

fn close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= TOL * want.abs().max(1.0),
        "{what}: got {got}, want {want}"
    );
}

fn periodic(signal: SignalKind) -> TriggerParams<f64> {
    TriggerParams::periodic(DT)
        .unwrap()
        .with_signal(signal, SignalMode::Level)
        .unwrap()
}

#[test]
fn agent_size() {
    // The table of README, "On a microcontroller" (m = 1; 1, 4 and 8 neighbour slots).
    let sizes = [
        [
            size_of::<Agent<f32, 1, 1>>(),
            size_of::<Agent<f32, 1, 4>>(),
            size_of::<Agent<f32, 1, 8>>(),
        ],
        [
            size_of::<Agent<f64, 1, 1>>(),
            size_of::<Agent<f64, 1, 4>>(),
            size_of::<Agent<f64, 1, 8>>(),
        ],
    ];
    println!(
        "size_of::<Agent<T, 1, N>>() for N = 1, 4, 8: f32 {:?}, f64 {:?}",
        sizes[0], sizes[1]
    );
    println!(
        "size_of::<Agent<f64, 2, 8>>() = {}",
        size_of::<Agent<f64, 2, 8>>()
    );
    // The numbers stated in the `Agent` doc comment (agent.rs), lib.rs and the README.
    assert_eq!(sizes, [[176, 208, 256], [296, 368, 464]]);
}

#[test]
fn single_pinned_agent_tracks_a_constant_leader() {
    // K = 2, tau = 0.5, pinned (b = 1), no neighbours, alpha = 0.5, zero drift,
    // leader at x0 = 0 with v0 = 0, periodic(dt) on the tracking error.
    let (k, tau, alpha) = (2.0, 0.5, 0.5);
    let params = AgentParams::new(
        ReachingLaw::new(k, tau).unwrap(),
        periodic(SignalKind::Tracking),
        1.0,
        [alpha],
        DT,
    )
    .unwrap();
    let mut agent = Agent::<f64, 1, 8>::new(params, &[]).unwrap();
    let drift = |_t: f64, _x: &[f64], out: &mut [f64]| out[0] = 0.0;
    agent.observe_leader([0.0], [0.0]).unwrap();

    // t = 0: x = 4.5, e = x - x0 - alpha = 4, sigma = b (x - alpha - x0) = 4,
    // u = -f + (b v0 - r(sigma)) / b = -K |e|^tau sign(e) = -2 * sqrt(4) = -4.
    let mut x = 4.5;
    let out = agent.init(0, &[x], &[0.0], &drift).unwrap();
    assert!(out.decision.fired);
    assert_eq!(out.decision.reason, Reason::Init);
    close(out.u[0], -4.0, "u at t = 0");
    close(out.sigma[0], 4.0, "sigma at t = 0");
    close(out.decision.signal, 4.0, "signal |e| at t = 0");
    // broadcast = (x - alpha, f + u) = (4, 0 - 4)
    assert_eq!(
        out.broadcast,
        Some(Broadcast {
            x: [4.0],
            v: [-4.0]
        })
    );
    assert_eq!(agent.control(), out.u);

    // Then explicit Euler x += dt (f + u); periodic(dt) samples every tick and the
    // control is again -K |e|^tau sign(e) with the new e.
    // By hand for the first step: x1 = 4.5 + 0.1 (-4) = 4.1, e1 = 3.6, u1 = -2 sqrt 3.6.
    let mut u = out.u[0];
    for step in 1..=40 {
        x += DT * u;
        let out = agent.step(step, &[x], &[u], &drift).unwrap();
        assert!(out.decision.fired, "tick {step}");
        assert_eq!(out.decision.reason, Reason::Trigger);
        let e: f64 = x - 0.0 - alpha;
        let want = -k * e.abs().powf(tau) * e.signum();
        if step == 1 {
            close(x, 4.1, "x at tick 1");
            close(out.u[0], -2.0 * 3.6f64.sqrt(), "u at tick 1");
        }
        close(out.u[0], want, &format!("u at tick {step}"));
        close(out.sigma[0], e, &format!("sigma at tick {step}"));
        let b = out.broadcast.expect("fired, so it broadcasts");
        close(b.x[0], x - alpha, "broadcast x");
        close(b.v[0], 0.0 + out.u[0], "broadcast v");
        u = out.u[0];
    }
    // Continuous time: sqrt(e) = 2 - t reaches 0 at t = 2 (20 ticks); the sampled law
    // then chatters in a band where dt K sqrt|e| ~ 2 |e|, i.e. |e| ~ (dt K / 2)^2 = 0.01.
    let e = x - alpha;
    assert!(e.abs() < 0.05, "after 40 ticks e = {e}");
}

#[test]
fn first_tick_with_drift_and_moving_leader() {
    // K = 3, tau = 0.25, b = 2, no neighbours, alpha = -1, f(t, x) = t + 0.5 x,
    // leader x0 = 1, v0 = 0.75. At t = 0.2 and x = 16:
    // e = 16 - 1 - (-1) = 16, sigma = b (x - alpha - x0) = 32,
    // r(sigma) = 3 * 32^0.25 = 3 * 2^1.25, f = 0.2 + 8 = 8.2,
    // u = -8.2 + (2 * 0.75 - 3 * 2^1.25) / 2 = -7.45 - 1.5 * 2^1.25.
    let params = AgentParams::new(
        ReachingLaw::new(3.0, 0.25).unwrap(),
        periodic(SignalKind::Tracking),
        2.0,
        [-1.0],
        DT,
    )
    .unwrap();
    let mut agent = Agent::<f64, 1, 4>::new(params, &[]).unwrap();
    agent.observe_leader([1.0], [0.75]).unwrap();
    let drift = |t: f64, x: &[f64], out: &mut [f64]| out[0] = t + 0.5 * x[0];
    // tick 2 of dt = 0.1: t = 0.2
    let out = agent.init(2, &[16.0], &[0.0], &drift).unwrap();
    let u = -7.45 - 1.5 * 2f64.powf(1.25);
    close(out.u[0], u, "u");
    close(out.sigma[0], 32.0, "sigma");
    close(out.decision.signal, 16.0, "|e|");
    let b = out.broadcast.unwrap();
    close(b.x[0], 17.0, "broadcast x = x - alpha");
    close(b.v[0], 8.2 + u, "broadcast v = f + u");
}

#[test]
fn two_dimensional_agent_is_element_wise() {
    // m = 2, K = 1, tau = 0.5, b = 1, alpha = (0, 0), zero drift, leader at 0:
    // e = (4, -9) -> u = (-sqrt 4, +sqrt 9) = (-2, 3).
    let params = AgentParams::new(
        ReachingLaw::new(1.0, 0.5).unwrap(),
        periodic(SignalKind::Tracking),
        1.0,
        [0.0, 0.0],
        DT,
    )
    .unwrap();
    let mut agent = Agent::<f64, 2, 2>::new(params, &[]).unwrap();
    let drift = |_t: f64, _x: &[f64], out: &mut [f64]| out.fill(0.0);
    agent.observe_leader([0.0; 2], [0.0; 2]).unwrap();
    let out = agent.init(0, &[4.0, -9.0], &[0.0, 0.0], &drift).unwrap();
    close(out.u[0], -2.0, "u_0");
    close(out.u[1], 3.0, "u_1");
    // signal = Euclidean norm of e = sqrt(16 + 81)
    close(out.decision.signal, 97f64.sqrt(), "|e|");
}

#[test]
fn capacity_and_graph_validation() {
    let law = ReachingLaw::<f64>::new(1.0, 0.5).unwrap();
    let sigma = periodic(SignalKind::Sigma);
    // Three neighbours do not fit in N = 2.
    let params = AgentParams::new(law, sigma, 1.0, [0.0], DT).unwrap();
    let err = Agent::<f64, 1, 2>::new(params, &[1.0, 1.0, 1.0]).unwrap_err();
    assert_eq!(
        err,
        ConfigError::Capacity {
            field: "adjacency",
            requested: 3,
            capacity: 2
        }
    );
    // Exactly at capacity is fine, and the in-degree is the weights' sum.
    let agent = Agent::<f64, 1, 2>::new(params, &[1.0, 0.25]).unwrap();
    assert_eq!(agent.in_degree(), 1.25);
    assert_eq!(agent.neighbours(), 2);
    // A negative or NaN weight.
    for w in [-1.0, f64::NAN] {
        let err = Agent::<f64, 1, 2>::new(params, &[1.0, w]).unwrap_err();
        assert_eq!(err.field(), "adjacency");
    }
    // A tracking-error trigger on an unpinned agent cannot know e_i.
    let p = AgentParams::new(law, periodic(SignalKind::Tracking), 0.0, [0.0], DT).unwrap();
    let err = Agent::<f64, 1, 2>::new(p, &[1.0]).unwrap_err();
    assert_eq!(err.field(), "signal");
    // An agent that hears neither a neighbour nor the leader (no weights, or zero ones).
    let p = AgentParams::new(law, sigma, 0.0, [0.0], DT).unwrap();
    for weights in [&[][..], &[0.0, 0.0][..]] {
        let err = Agent::<f64, 1, 2>::new(p, weights).unwrap_err();
        assert_eq!(err.field(), "pinning");
        assert!(matches!(err, ConfigError::Inconsistent { .. }));
    }
    // Non-finite offset, negative pinning, a tick period that is not > 0.
    let err = AgentParams::new(law, sigma, 1.0, [f64::NAN], DT).unwrap_err();
    assert_eq!(err.field(), "offset");
    let err = AgentParams::new(law, sigma, -1.0, [0.0], DT).unwrap_err();
    assert_eq!(err.field(), "pinning");
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let err = AgentParams::new(law, sigma, 1.0, [0.0], dt).unwrap_err();
        assert_eq!(err.field(), "dt", "dt = {dt}");
    }
}

#[test]
fn misuse_is_an_error_and_changes_nothing() {
    let law = ReachingLaw::<f32>::new(1.0, 0.5).unwrap();
    let trigger = TriggerParams::static_threshold(0.1)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap();
    let drift = |_t: f32, _x: &[f32], out: &mut [f32]| out[0] = 0.0;
    let b = Broadcast { x: [1.0], v: [0.5] };

    // Not pinned, two neighbours.
    let p = AgentParams::new(law, trigger, 0.0, [0.0], 1e-3).unwrap();
    let mut agent = Agent::<f32, 1, 4>::new(p, &[1.0, 2.0]).unwrap();
    let before = agent;
    // Slot 2 is within the capacity N = 4 but beyond the agent's two neighbours.
    assert_eq!(
        agent.receive(2, &b),
        Err(AgentError::Slot {
            slot: 2,
            neighbours: 2
        })
    );
    assert_eq!(
        agent.receive(usize::MAX, &b),
        Err(AgentError::Slot {
            slot: usize::MAX,
            neighbours: 2
        })
    );
    assert_eq!(
        agent.observe_leader([0.0], [0.0]),
        Err(AgentError::NotPinned)
    );
    assert_eq!(
        agent.step(1, &[0.0], &[0.0], &drift),
        Err(AgentError::NotStarted)
    );
    assert_eq!(agent, before, "a refused call changed the agent");
    assert_eq!(agent.last_event_tick(), None);

    assert_eq!(agent.receive(1, &b), Ok(()));
    agent.init(5, &[2.0], &[0.0], &drift).unwrap();
    assert_eq!(agent.last_event_tick(), Some(5));
    agent.step(6, &[2.0], &[0.0], &drift).unwrap();
    let before = agent;
    for tick in [6, 3] {
        assert_eq!(
            agent.step(tick, &[2.0], &[0.0], &drift),
            Err(AgentError::TickNotAdvancing { tick, previous: 6 })
        );
    }
    assert_eq!(agent, before, "a refused step changed the agent");
    // Ticks may be skipped.
    assert!(agent.step(100, &[2.0], &[0.0], &drift).is_ok());

    // A pinned agent must have seen the leader before it samples.
    let p = AgentParams::new(law, trigger, 1.0, [0.0], 1e-3).unwrap();
    let mut pinned = Agent::<f32, 1, 4>::new(p, &[]).unwrap();
    assert_eq!(
        pinned.init(0, &[2.0], &[0.0], &drift),
        Err(AgentError::LeaderMissing)
    );
    pinned.observe_leader([0.0], [0.0]).unwrap();
    assert!(pinned.init(0, &[2.0], &[0.0], &drift).is_ok());
}

#[test]
fn periodic_is_exact_far_from_the_epoch() {
    // periodic(0.01) at 1 kHz: an event every 10 ticks. Started at tick 99_900_000
    // (t = 99,900 s, where f32 resolves 7.8 ms) and run to 1e8 ticks: 10,000 events, each
    // exactly 10 ticks after the last, in f32 as in f64. The tick clock alone over all
    // 1e8 ticks is the unit test `clock::tests::periodic_over_1e8_ticks`.
    fn run<T: etsmc_core::Real>(h: T, dt: T) -> Vec<u64> {
        let law = ReachingLaw::new(T::one(), T::one() / (T::one() + T::one())).unwrap();
        let trigger = TriggerParams::periodic(h)
            .unwrap()
            .with_signal(SignalKind::Sigma, SignalMode::Level)
            .unwrap();
        let p = AgentParams::new(law, trigger, T::zero(), [T::zero()], dt).unwrap();
        let mut agent = Agent::<T, 1, 4>::new(p, &[T::one()]).unwrap();
        let drift = |_t: T, _x: &[T], out: &mut [T]| out[0] = T::zero();
        let (start, end) = (99_900_000u64, 100_000_000u64);
        agent
            .init(start, &[T::one()], &[T::zero()], &drift)
            .unwrap();
        let mut fired = Vec::new();
        for tick in start + 1..=end {
            let out = agent.step(tick, &[T::one()], &[T::zero()], &drift).unwrap();
            if out.decision.fired {
                assert_eq!(out.decision.reason, Reason::Trigger);
                fired.push(tick);
            }
        }
        fired
    }
    let want: Vec<u64> = (1..=10_000).map(|k| 99_900_000 + 10 * k).collect();
    assert_eq!(run::<f32>(0.01, 0.001), want, "f32");
    assert_eq!(run::<f64>(0.01, 0.001), want, "f64");
}

#[test]
fn dwell_and_heartbeat_are_whole_ticks_in_f32() {
    // static(c0) on |sigma| that is always above c0: the rule wants to fire at every
    // tick; min_interval = 0.003 lets it every 3 ticks. With |sigma| below c0 instead,
    // the heartbeat max_interval = 0.25 fires every 250 ticks. Far from the epoch.
    let run = |x: f32| {
        let trigger = TriggerParams::static_threshold(1.0)
            .unwrap()
            .with_signal(SignalKind::Sigma, SignalMode::Level)
            .unwrap()
            .with_max_interval(0.25)
            .unwrap()
            .with_min_interval(0.003)
            .unwrap();
        let law = ReachingLaw::new(1.0, 0.5).unwrap();
        let p = AgentParams::new(law, trigger, 0.0, [0.0], 0.001).unwrap();
        let mut agent = Agent::<f32, 1, 4>::new(p, &[1.0]).unwrap();
        let drift = |_t: f32, _x: &[f32], out: &mut [f32]| out[0] = 0.0;
        let start = 50_000_000u64;
        agent.init(start, &[x], &[0.0], &drift).unwrap();
        let mut gaps = Vec::new();
        let mut last = start;
        for tick in start + 1..=start + 3000 {
            let out = agent.step(tick, &[x], &[0.0], &drift).unwrap();
            if out.decision.fired {
                gaps.push((tick - last, out.decision.reason));
                last = tick;
            }
        }
        gaps
    };
    assert_eq!(run(5.0), vec![(3, Reason::Trigger); 1000]);
    assert_eq!(run(0.5), vec![(250, Reason::Heartbeat); 12]);
}

#[test]
fn two_agent_chain_by_hand() {
    // Agent 1: pinned (b1 = 1), no neighbours, alpha1 = 0, f1 = 0.
    // Agent 2: hears agent 1 with a21 = 2, not pinned, alpha2 = 1, f2(t, x) = 0.1 x,
    //          signal sigma. Both K = 1, tau = 0.5, periodic(dt). Leader fixed at 0.
    let law = ReachingLaw::<f64>::new(1.0, 0.5).unwrap();
    let (a21, alpha2) = (2.0, 1.0);
    let p1 = AgentParams::new(law, periodic(SignalKind::Sigma), 1.0, [0.0], DT).unwrap();
    let p2 = AgentParams::new(law, periodic(SignalKind::Sigma), 0.0, [alpha2], DT).unwrap();
    let mut ag1 = Agent::<f64, 1, 4>::new(p1, &[]).unwrap();
    let mut ag2 = Agent::<f64, 1, 4>::new(p2, &[a21]).unwrap();
    let f1 = |_t: f64, _x: &[f64], out: &mut [f64]| out[0] = 0.0;
    let f2 = |_t: f64, x: &[f64], out: &mut [f64]| out[0] = 0.1 * x[0];
    let r = |s: f64| s.abs().sqrt() * s.signum();

    let (mut x1, mut x2) = (4.0, 10.0);
    ag1.observe_leader([0.0], [0.0]).unwrap();
    // Before the first update the broadcasts are x_j(0) - alpha_j with v = 0
    // (docs/scenario.md, `[controller]`).
    ag2.receive(
        0,
        &Broadcast {
            x: [x1 - 0.0],
            v: [0.0],
        },
    )
    .unwrap();

    // t = 0, agent 1: sigma1 = 1 (4 - 0 - 0) = 4, u1 = -0 + (0 - sqrt 4) / 1 = -2,
    // broadcast (4, 0 + (-2)).
    let o1 = ag1.init(0, &[x1], &[0.0], &f1).unwrap();
    close(o1.sigma[0], 4.0, "sigma1(0)");
    close(o1.u[0], -2.0, "u1(0)");
    let b1 = o1.broadcast.unwrap();
    assert_eq!(
        b1,
        Broadcast {
            x: [4.0],
            v: [-2.0]
        }
    );
    // t = 0, agent 2 (sees x1(0) = 4 with v = 0):
    // sigma2 = a21 ((x2 - alpha2) - xhat1) = 2 (9 - 4) = 10,
    // u2 = -f2 + (a21 vhat1 - r(sigma2)) / a21 = -1 + (0 - sqrt 10) / 2.
    let o2 = ag2.init(0, &[x2], &[0.0], &f2).unwrap();
    close(o2.sigma[0], 10.0, "sigma2(0)");
    close(o2.u[0], -1.0 - 10f64.sqrt() / 2.0, "u2(0)");
    let b2 = o2.broadcast.unwrap();
    close(b2.x[0], 9.0, "broadcast2 x");
    close(
        b2.v[0],
        -10f64.sqrt() / 2.0,
        "broadcast2 v = f2 + u2 = 1 - 1 - sqrt(10)/2",
    );

    // Euler over [0, dt] with held controls: x1 = 4 - 0.2 = 3.8,
    // x2 = 10 + 0.1 (1 - 1 - sqrt(10)/2) = 10 - 0.05 sqrt 10.
    let (mut u1, mut u2) = (o1.u[0], o2.u[0]);
    x1 += DT * (0.0 + u1);
    x2 += DT * (0.1 * x2 + u2);
    close(x1, 3.8, "x1(dt)");
    close(x2, 10.0 - 0.05 * 10f64.sqrt(), "x2(dt)");
    // Agent 1's t = 0 broadcast becomes visible to agent 2 now.
    ag2.receive(0, &b1).unwrap();

    // t = dt: sigma2 = 2 ((x2 - 1) - 4) = 10 - 0.1 sqrt 10,
    // u2 = -0.1 x2 + (2 (-2) - sqrt(sigma2)) / 2.
    let s2 = 10.0 - 0.1 * 10f64.sqrt();
    let o2 = ag2.step(1, &[x2], &[0.1 * x2 + u2], &f2).unwrap();
    close(o2.sigma[0], s2, "sigma2(dt)");
    close(
        o2.u[0],
        -0.1 * x2 + (2.0 * -2.0 - s2.sqrt()) / 2.0,
        "u2(dt)",
    );
    close(o2.decision.signal, s2, "agent 2's trigger sees |sigma2|");
    let o1 = ag1.step(1, &[x1], &[u1], &f1).unwrap();
    close(o1.u[0], -(3.8f64.sqrt()), "u1(dt)");

    // A few more ticks against the `local` law's formulas (docs/scenario.md,
    // `[controller]`), evaluated in the test.
    let mut b1 = o1.broadcast.unwrap();
    u1 = o1.u[0];
    u2 = o2.u[0];
    for step in 2..=6 {
        x1 += DT * (0.0 + u1);
        x2 += DT * (0.1 * x2 + u2);
        // Agent 1's broadcast of the previous tick arrives (agent 1 hears nobody).
        ag2.receive(0, &b1).unwrap();
        let (xhat1, vhat1) = (b1.x[0], b1.v[0]);
        let sigma1 = 1.0 * (x1 - 0.0 - 0.0);
        let want_u1 = -0.0 + (1.0 * 0.0 - r(sigma1)) / 1.0;
        let sigma2 = a21 * ((x2 - alpha2) - xhat1);
        let want_u2 = -(0.1 * x2) + (a21 * vhat1 - r(sigma2)) / a21;
        let o1 = ag1.step(step, &[x1], &[u1], &f1).unwrap();
        let o2 = ag2.step(step, &[x2], &[0.1 * x2 + u2], &f2).unwrap();
        close(o1.sigma[0], sigma1, &format!("sigma1 at tick {step}"));
        close(o1.u[0], want_u1, &format!("u1 at tick {step}"));
        close(o2.sigma[0], sigma2, &format!("sigma2 at tick {step}"));
        close(o2.u[0], want_u2, &format!("u2 at tick {step}"));
        b1 = o1.broadcast.unwrap();
        let b2 = o2.broadcast.unwrap();
        close(b1.x[0], x1, "b1.x");
        close(b1.v[0], 0.0 + want_u1, "b1.v = f1 + u1");
        close(b2.x[0], x2 - alpha2, "b2.x");
        close(b2.v[0], 0.1 * x2 + want_u2, "b2.v = f2 + u2");
        u1 = o1.u[0];
        u2 = o2.u[0];
    }
}
