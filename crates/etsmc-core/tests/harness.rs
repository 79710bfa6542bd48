//! The harness against closed forms, graph theory, and a direct loop over `Agent::step`.
#![cfg(feature = "sim")]

mod common;

use etsmc_core::sim::preset::{Case, sinha2017};
use etsmc_core::sim::{FieldFn, ForcingFn, Graph, Law, Scenario, ScenarioSpec, SimError, run};
use etsmc_core::{
    Agent, AgentParams, Broadcast, ReachingLaw, Reason, SignalKind, SignalMode, TriggerParams,
};

fn zero_field() -> FieldFn {
    Box::new(|_, _, out| out.fill(0.0))
}

/// Single integrators, no edges, all pinned, constant leader at 0, cancel law, periodic(dt).
fn integrators(e0: &[f64], k: f64, tau: f64, dt: f64, t_end: f64) -> Scenario {
    let n = e0.len();
    let graph = Graph::from_edges(n, &[], &vec![1.0; n]).unwrap();
    let mut x0 = vec![0.0];
    x0.extend_from_slice(e0);
    let drifts: Vec<FieldFn> = (0..=n).map(|_| zero_field()).collect();
    let dist: Vec<Option<ForcingFn>> = (0..=n).map(|_| None).collect();
    Scenario::new(ScenarioSpec {
        k,
        tau,
        ..common::spec_1d(graph, x0, drifts, dist, dt, t_end)
    })
    .unwrap()
}

fn t_star(a: f64, k: f64, tau: f64) -> f64 {
    a.abs().powf(1.0 - tau) / (k * (1.0 - tau))
}

#[test]
fn reaching_time_matches_closed_form() {
    let dt: f64 = 1e-3;
    for &(k, tau) in &[(15.0f64, 0.5f64), (2.0, 0.3), (5.0, 0.7), (1.0, 0.5)] {
        let e0 = [10.0, -7.0, 0.5, -3.0];
        let band = (dt * k).powf(1.0 / (1.0 - tau));
        let t_end = e0.iter().map(|&e| t_star(e, k, tau)).fold(0.0, f64::max) + 1.0;
        let sc = integrators(&e0, k, tau, dt, t_end);
        let out = run(&sc).unwrap();
        let tr = out.trajectory.unwrap();
        assert_eq!(out.events.as_ref().unwrap().len(), 4 * (sc.steps() + 1));
        for (i, &e_init) in e0.iter().enumerate() {
            // Sampling every dt is an Euler map of the reaching law, which runs ahead of
            // the flow by about (dt/4) ln(e0/tol) for tau = 1/2; a tolerance of 5% of e0
            // (and well above the band) keeps that under one step.
            let tol = (10.0 * band).max(0.05 * e_init.abs());
            let agent = (i + 1) as u32;
            let rows: Vec<usize> = (0..tr.len()).filter(|&r| tr.agent[r] == agent).collect();
            let first = rows
                .iter()
                .position(|&r| tr.e[0][r].abs() <= tol)
                .expect("reaches the tolerance");
            let t_hit = tr.t[rows[first]];
            let expected = t_star(e_init, k, tau) - t_star(tol, k, tau);
            assert!(
                (t_hit - expected).abs() <= 2.0 * dt,
                "K={k} tau={tau} e0={e_init}: hit {t_hit}, closed form {expected}"
            );
            let settle = rows
                .iter()
                .position(|&r| tr.e[0][r].abs() <= band)
                .expect("enters the band");
            for &r in &rows[settle..] {
                assert!(
                    tr.e[0][r].abs() <= band * (1.0 + 1e-9),
                    "left the band at t = {}",
                    tr.t[r]
                );
            }
        }
    }
}

#[test]
fn paper_graph_report() {
    let sc = Scenario::new(sinha2017(Case::Nominal)).unwrap();
    let rep = sc.report();
    assert!(rep.reachable);
    let eig: Vec<f64> = rep.eig_l.iter().map(|e| e.0).collect();
    for (got, want) in eig.iter().zip([0.0, 1.0, 1.0, 1.0]) {
        assert!((got - want).abs() < 1e-6, "eig(L) = {eig:?}");
    }
    assert!(rep.eig_l.iter().all(|e| e.1.abs() < 1e-6));
    assert!((rep.lambda2.unwrap() - 1.0).abs() < 1e-6);
    assert!(
        rep.warnings.iter().any(|w| w.contains("beta")),
        "beta = 1 must be warned: {:?}",
        rep.warnings
    );
}

#[test]
fn unreachable_follower_is_named() {
    // 1 pinned, 2 <- 1, 3 and 4 listen only to each other.
    let edges = [(2, 1, 1.0), (3, 4, 1.0), (4, 3, 1.0)];
    let g = Graph::from_edges(4, &edges, &[1.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(g.unreachable(), vec![3, 4]);
    let err = g.require_reachable().unwrap_err();
    assert_eq!(
        err,
        SimError::Unreachable {
            followers: vec![3, 4]
        }
    );
    assert!(err.to_string().contains("[3, 4]"));
    // H is singular exactly then.
    assert!(g.h_matrix().determinant().abs() < 1e-12);
}

#[test]
fn cycle_with_one_pinned_follower_is_accepted() {
    let edges = [(1, 3, 1.0), (2, 1, 1.0), (3, 2, 1.0)];
    let g = Graph::from_edges(3, &edges, &[0.0, 1.0, 0.0]).unwrap();
    assert!(g.unreachable().is_empty());
    assert!(g.h_matrix().determinant().abs() > 1e-6);
    let rep = g.report(Some(0.5));
    assert!(rep.reachable);
    // Directed 3-cycle: eig(L) = 1 - exp(2 pi i k / 3) = {0, 1.5 +- 0.866i}.
    assert!((rep.lambda2.unwrap() - 1.5).abs() < 1e-9);
    assert!(rep.warnings.is_empty(), "{:?}", rep.warnings);
}

#[test]
fn graph_input_errors_name_the_field() {
    let e = Graph::from_dense(2, &[0.0, 1.0, 1.0], &[1.0, 0.0]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("graph.adjacency"));
    let e = Graph::from_dense(2, &[0.0, -1.0, 1.0, 0.0], &[1.0, 0.0]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("graph.adjacency[0][1]"));
    let e = Graph::from_edges(2, &[(1, 1, 1.0)], &[1.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("self-loop"));
    let e = Graph::from_edges(2, &[(1, 3, 1.0)], &[1.0, 0.0]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("graph.edges[0]"));
    let e = Graph::from_edges(2, &[], &[1.0]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("graph.pinning"));
    // Refused before any buffer of that size is made.
    let too_many = etsmc_core::sim::MAX_FOLLOWERS + 1;
    let e = Graph::from_edges(too_many, &[], &[]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("followers"));
    assert!(e.to_string().contains(&too_many.to_string()), "{e}");
    // n * n overflows usize: a wrong size, not a wrapped product.
    let e = Graph::from_dense(1 << 33, &[0.0; 4], &[]).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("graph.adjacency"));
}

#[test]
fn paper_preset_every_case_is_finite() {
    for case in Case::ALL {
        let mut spec = sinha2017(case);
        spec.t_end = 3.0;
        spec.dt = 1e-3;
        let sc = Scenario::new(spec).unwrap();
        let out = run(&sc).unwrap();
        let tr = out.trajectory.as_ref().unwrap();
        assert_eq!(tr.len(), (sc.steps() + 1) * 5);
        assert!(tr.x[0].iter().all(|v| v.is_finite()), "{case:?}");
        let ev = out.events.as_ref().unwrap();
        assert!(ev.u[0].iter().all(|v| v.is_finite()));
        assert_eq!(
            ev.reason
                .iter()
                .filter(|r| **r == Reason::Init.code())
                .count(),
            4
        );
        for i in 0..4 {
            assert!(out.summary.events[i] >= 1);
            assert!(out.summary.events[i] as usize <= sc.steps() + 1);
            assert!(out.summary.final_error[i].is_finite());
        }
    }
}

#[test]
fn non_finite_state_stops_with_partial_result() {
    // x' = x^2 + u with the control held from t = 0: the paper law with H = 2 gives
    // u = -(r(2) + 1) / 2 ~ -0.5, so x' = x^2 - a, a = 0.5 + 7e-4, which blows up at
    // t* = ln((1 + sqrt a) / (1 - sqrt a)) / (2 sqrt a) ~ 1.246.
    let graph = Graph::from_edges(1, &[], &[2.0]).unwrap();
    let drifts: Vec<FieldFn> = vec![zero_field(), Box::new(|_, x, out| out[0] = x[0] * x[0])];
    let sc = Scenario::new(ScenarioSpec {
        settle_tol: 1e-2,
        law: Law::Paper,
        k: 1e-3,
        triggers: vec![TriggerParams::periodic(10.0).unwrap()].into(),
        ..common::spec_1d(graph, vec![0.0, 1.0], drifts, vec![None, None], 1e-3, 5.0)
    })
    .unwrap();
    let Err(fail) = run(&sc) else {
        panic!("the run must fail")
    };
    let a: f64 = 0.5 * (1.0 + 1e-3 * 2f64.sqrt());
    let t_blow = ((1.0 + a.sqrt()) / (1.0 - a.sqrt())).ln() / (2.0 * a.sqrt());
    match fail.error {
        SimError::NonFinite {
            agent, t, value, ..
        } => {
            assert_eq!(agent, 1);
            assert!(
                t > t_blow - 0.01 && t < t_blow + 0.05,
                "t = {t}, blow-up at {t_blow}"
            );
            assert!(!value.is_finite());
        }
        ref other => panic!("unexpected {other}"),
    }
    let tr = fail.partial.trajectory.as_ref().unwrap();
    assert!(tr.len() > 2000);
    assert!(tr.x[0].iter().all(|v| v.is_finite()));
}

// ---- the `local` law: harness against a direct loop over `Agent::step` ----

const N: usize = 4;
// (receiver, sender, weight), followers 1..N; 1 <- 2, 2 <- 3, 3 <- 1 (a cycle), 4 <- 3.
const EDGES: [(usize, usize, f64); 4] = [(1, 2, 1.0), (2, 3, 0.5), (3, 1, 1.0), (4, 3, 2.0)];
const PIN: [f64; N] = [1.0, 0.0, 0.0, 0.5];
const X0: [f64; N + 1] = [0.0, 3.0, -2.0, 1.0, -4.0];
const ALPHA: [f64; N] = [0.5, -0.5, 1.0, 0.0];

fn drift(i: usize, t: f64, x: f64) -> f64 {
    match i {
        0 => t.cos(),
        1 => 0.1 * x.sin(),
        2 => -0.5 * x + (2.0 * t).sin(),
        3 => x.cos(),
        _ => 0.2 * x * t.cos(),
    }
}

fn disturbance(i: usize, t: f64) -> f64 {
    if i == 2 { 0.1 * (3.0 * t).sin() } else { 0.0 }
}

fn local_scenario(triggers: [TriggerParams<f64>; N], dt: f64, t_end: f64) -> Scenario {
    let graph = Graph::from_edges(N, &EDGES, &PIN).unwrap();
    let drifts: Vec<FieldFn> = (0..=N)
        .map(|i| {
            Box::new(move |t, x: &[f64], out: &mut [f64]| out[0] = drift(i, t, x[0])) as FieldFn
        })
        .collect();
    let dist: Vec<Option<ForcingFn>> = (0..=N)
        .map(|i| {
            (i == 2).then(|| {
                Box::new(move |t, out: &mut [f64]| out[0] = disturbance(i, t)) as ForcingFn
            })
        })
        .collect();
    Scenario::new(ScenarioSpec {
        settle_tol: 1e-2,
        law: Law::Local,
        k: 3.0,
        tau: 0.6,
        triggers: triggers.to_vec().into(),
        offsets: ALPHA.to_vec(),
        ..common::spec_1d(graph, X0.to_vec(), drifts, dist, dt, t_end)
    })
    .unwrap()
}

/// (agent, t, u) of every event, from a loop over `Agent::step` with its own RK4
/// (follower `i + 1` on `triggers[i]`).
fn agent_loop(
    triggers: [TriggerParams<f64>; N],
    dt: f64,
    steps: usize,
) -> Vec<(u32, f64, f64, Reason)> {
    let reaching = ReachingLaw::new(3.0, 0.6).unwrap();
    let senders: Vec<Vec<(usize, f64)>> = (1..=N)
        .map(|i| {
            let mut s: Vec<(usize, f64)> = EDGES
                .iter()
                .filter(|e| e.0 == i)
                .map(|e| (e.1, e.2))
                .collect();
            s.sort_by_key(|e| e.0);
            s
        })
        .collect();
    let mut agents: Vec<Agent<f64, 1, 4>> = (0..N)
        .map(|i| {
            let w: Vec<f64> = senders[i].iter().map(|s| s.1).collect();
            let p = AgentParams::new(reaching, triggers[i], PIN[i], [ALPHA[i]], dt).unwrap();
            let mut a = Agent::new(p, &w).unwrap();
            assert_eq!(a.in_degree(), w.iter().sum::<f64>());
            for (slot, &(j, _)) in senders[i].iter().enumerate() {
                a.receive(
                    slot,
                    &Broadcast {
                        x: [X0[j] - ALPHA[j - 1]],
                        v: [0.0],
                    },
                )
                .unwrap();
            }
            a
        })
        .collect();
    let mut x = X0;
    let mut u = [0.0; N];
    let mut log = Vec::new();
    let rate = |t: f64, x: &[f64; N + 1], u: &[f64; N]| {
        let mut r = [0.0; N + 1];
        r[0] = drift(0, t, x[0]);
        for i in 1..=N {
            r[i] = drift(i, t, x[i]) + u[i - 1] + disturbance(i, t);
        }
        r
    };
    for k in 0..=steps {
        let t = k as f64 * dt;
        if k > 0 {
            let t0 = (k - 1) as f64 * dt;
            let h2 = 0.5 * dt;
            let k1 = rate(t0, &x, &u);
            let mut s = [0.0; N + 1];
            for q in 0..=N {
                s[q] = x[q] + h2 * k1[q];
            }
            let k2 = rate(t0 + h2, &s, &u);
            for q in 0..=N {
                s[q] = x[q] + h2 * k2[q];
            }
            let k3 = rate(t0 + h2, &s, &u);
            for q in 0..=N {
                s[q] = x[q] + dt * k3[q];
            }
            let k4 = rate(t, &s, &u);
            for q in 0..=N {
                x[q] += dt / 6.0 * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]);
            }
        }
        let xdot = rate(t, &x, &u);
        let mut sent: Vec<(usize, Broadcast<f64, 1>)> = Vec::new();
        for i in 0..N {
            if PIN[i] > 0.0 {
                agents[i]
                    .observe_leader([x[0]], [drift(0, t, x[0])])
                    .unwrap();
            }
            let dyn_i = move |t: f64, xs: &[f64], out: &mut [f64]| out[0] = drift(i + 1, t, xs[0]);
            let out = if k == 0 {
                agents[i].init(0, &[x[i + 1]], &[xdot[i + 1]], &dyn_i)
            } else {
                agents[i].step(k as u64, &[x[i + 1]], &[xdot[i + 1]], &dyn_i)
            }
            .unwrap();
            if let Some(b) = out.broadcast {
                sent.push((i + 1, b));
                log.push(((i + 1) as u32, t, out.u[0], out.decision.reason));
            }
            u[i] = out.u[0];
        }
        for (from, b) in sent {
            for (r, s) in senders.iter().enumerate() {
                if let Some(slot) = s.iter().position(|e| e.0 == from) {
                    agents[r].receive(slot, &b).unwrap();
                }
            }
        }
    }
    log
}

/// The harness's events under `local` against [`agent_loop`]'s, every follower on
/// `triggers[i]`: when they share one, the harness runs its pass compiled for that rule;
/// otherwise the pass that looks each follower's trigger up.
fn assert_same_events(triggers: [TriggerParams<f64>; N]) {
    let (dt, t_end) = (1e-3, 4.0);
    let sc = local_scenario(triggers, dt, t_end);
    let out = run(&sc).unwrap();
    let ev = out.events.unwrap();
    let direct = agent_loop(triggers, dt, sc.steps());
    let mut harness: Vec<(u32, f64, f64, Reason)> = (0..ev.len())
        .map(|q| {
            (
                ev.agent[q],
                ev.t[q],
                ev.u[0][q],
                Reason::from_code(ev.reason[q]),
            )
        })
        .collect();
    // The harness logs by tick, then by agent; so does the loop.
    assert_eq!(harness.len(), direct.len(), "event counts differ");
    assert!(
        harness.len() > 4 * 5,
        "too few events to compare: {}",
        harness.len()
    );
    for (h, d) in harness.drain(..).zip(direct) {
        assert_eq!((h.0, h.3), (d.0, d.3));
        assert_eq!(h.1, d.1);
        assert!(
            (h.2 - d.2).abs() <= 1e-12 * (1.0 + d.2.abs()),
            "{h:?} vs {d:?}"
        );
    }
}

#[test]
fn local_law_equals_agent_loop_sinha2017_on_sigma() {
    let p = TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap();
    assert_same_events([p; N]);
}

#[test]
fn local_law_equals_agent_loop_static_with_dwell_and_heartbeat() {
    let p = TriggerParams::static_threshold(0.05)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap()
        .with_max_interval(0.2)
        .unwrap()
        .with_min_interval(0.01)
        .unwrap();
    assert_same_events([p; N]);
}

/// The sigma gap, as the swarm's trigger watches it.
fn on_sigma_gap(p: TriggerParams<f64>) -> TriggerParams<f64> {
    p.with_signal(SignalKind::Sigma, SignalMode::Gap).unwrap()
}

#[test]
fn local_law_equals_agent_loop_periodic() {
    assert_same_events([on_sigma_gap(TriggerParams::periodic(0.005).unwrap()); N]);
}

#[test]
fn local_law_equals_agent_loop_relative() {
    assert_same_events([on_sigma_gap(TriggerParams::relative(0.5, 1e-3).unwrap()); N]);
}

#[test]
fn local_law_equals_agent_loop_decaying_with_heartbeat() {
    let p = TriggerParams::decaying(1e-3, 0.05, 1.0).unwrap();
    let p = on_sigma_gap(p).with_max_interval(0.1).unwrap();
    assert_same_events([p; N]);
}

#[test]
fn local_law_equals_agent_loop_dynamic() {
    let p = TriggerParams::dynamic(0.5, 2.0, 1.0, 0.01).unwrap();
    assert_same_events([on_sigma_gap(p); N]);
}

#[test]
fn local_law_equals_agent_loop_followers_on_different_rules() {
    let sinha = TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0).unwrap();
    let decaying = TriggerParams::decaying(1e-3, 0.05, 1.0).unwrap();
    let periodic = TriggerParams::periodic(0.004).unwrap();
    let with_dwell = on_sigma_gap(sinha).with_min_interval(0.01).unwrap();
    assert_same_events([
        on_sigma_gap(sinha),
        on_sigma_gap(decaying),
        on_sigma_gap(periodic),
        with_dwell,
    ]);
}

#[test]
fn local_law_converges() {
    let p = TriggerParams::periodic(1e-3)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Level)
        .unwrap();
    let sc = local_scenario([p; N], 1e-3, 8.0);
    let out = run(&sc).unwrap();
    for i in 0..N {
        assert!(
            out.summary.final_error[i] < 0.05,
            "follower {}: {}",
            i + 1,
            out.summary.final_error[i]
        );
    }
}

// ---- the paper preset as expressions (ScenarioDesc) against the Rust closures ----

fn paper_desc(law: &str) -> etsmc_core::sim::ScenarioDesc {
    common::paper_desc(law, "0.3*sin(pi^2*t^2)", [2.0, 4.0, -2.0, -4.0], 2.0, 1e-3)
}

#[test]
fn expression_scenario_matches_the_rust_preset() {
    let from_text = run(&paper_desc("paper").build().unwrap()).unwrap();
    let mut spec = sinha2017(Case::FormationMatched);
    spec.t_end = 2.0;
    spec.dt = 1e-3;
    let from_rust = run(&Scenario::new(spec).unwrap()).unwrap();
    let (a, b) = (
        from_text.trajectory.as_ref().unwrap(),
        from_rust.trajectory.as_ref().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    let worst = a.x[0]
        .iter()
        .zip(&b.x[0])
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |x_expr - x_rust| = {worst}");
    assert_eq!(
        from_text.events.as_ref().unwrap().len(),
        from_rust.events.as_ref().unwrap().len()
    );
}

#[test]
fn desc_errors_name_the_field() {
    let mut d = paper_desc("paper");
    d.trigger.params.push(("h".into(), 1.0));
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("trigger.h")
    );
    let mut d = paper_desc("paper");
    d.trigger.params.retain(|p| p.0 != "g2");
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("trigger.g2")
    );
    let mut d = paper_desc("nope");
    d.law = "nope".into();
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("controller.law")
    );
    let mut d = paper_desc("paper");
    d.followers[2].dynamics[0] = "sin(x) + foo".into();
    match d.build().err().unwrap() {
        SimError::Expression { field, column, .. } => {
            assert_eq!(field.to_string(), "followers[3].dynamics");
            assert_eq!(column, 10);
        }
        other => panic!("unexpected {other}"),
    }
    let mut d = paper_desc("paper");
    d.followers[0].disturbance[0] = "sin(x)".into();
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("followers[1].disturbance")
    );
    // The local law cannot use the tracking error on unpinned followers: the scenario's
    // trigger, which follower 3 takes, is named, and the follower in the message.
    let d = paper_desc("local");
    let e = d.build().err().unwrap();
    assert_eq!(e.field().as_deref(), Some("trigger.signal"));
    assert!(
        e.to_string().starts_with("trigger.signal: follower 3: "),
        "{e}"
    );
    // A follower's own trigger is named as its own.
    let mut d = paper_desc("local");
    let mut sigma = d.trigger.clone();
    sigma.signal = "sigma".into();
    for f in &mut d.followers {
        f.trigger = Some(sigma.clone());
    }
    d.followers[2].trigger = Some(paper_desc("local").trigger);
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("followers[3].trigger.signal")
    );
    let mut d = paper_desc("paper");
    d.k = -1.0;
    assert_eq!(
        d.build().err().unwrap().field().as_deref(),
        Some("controller.K")
    );
}
