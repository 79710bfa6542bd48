//! Scaffolding shared by the integration tests (each test file is its own crate and
//! takes what it needs with `mod common;`).
#![allow(dead_code)]

/// Followers 1..n on a chain (follower i + 1 hears i) with a chord of weight 0.5 from
/// every fifth follower, and followers 1, 1 + `pin_every`, ... pinned: the edge list
/// `(i, j, a_ij)` and the pinning gains.
pub fn chain_with_chords(n: usize, pin_every: usize) -> (Vec<(usize, usize, f64)>, Vec<f64>) {
    let mut edges = Vec::new();
    for i in 1..n {
        edges.push((i + 1, i, 1.0));
        if i % 5 == 0 {
            edges.push((i + 1, (i * 37) % i + 1, 0.5));
        }
    }
    let mut pinning = vec![0.0; n];
    for p in pinning.iter_mut().step_by(pin_every) {
        *p = 1.0;
    }
    (edges, pinning)
}

/// The dynamics of the paper's four followers (its section V; the preset `sinha2017`), in
/// follower order.
pub const PAPER_DYNAMICS: [&str; 4] = [
    "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
    "0.1*sin(x) + cos(2*pi*t)",
    "-x*cos(t) - sin(x) - cos(x)",
    "sin(x) + cos(exp(-x*t))",
];

/// The paper's leader (`x0 = 0`, undisturbed) and the definition of `u0` it uses.
pub fn paper_leader() -> (Vec<(String, String)>, etsmc_core::sim::AgentDesc) {
    let definitions = vec![("u0".into(), "2*cos(0.1*pi*t)/(1 + exp(-t))".into())];
    let leader = etsmc_core::sim::AgentDesc {
        dynamics: vec!["u0*cos(t) + 0.2*sin(x)".into()],
        x0: vec![0.0],
        offset: vec![0.0],
        disturbance: vec!["0".into()],
        trigger: None,
    };
    (definitions, leader)
}

/// The paper's example (its section V; the preset `sinha2017`) as expressions: the leader, the four followers
/// with offsets `alpha` and the disturbance `dist` each, law `law`, the sinha2017
/// trigger on the tracking error; full recording.
pub fn paper_desc(
    law: &str,
    dist: &str,
    alpha: [f64; 4],
    t_end: f64,
    dt: f64,
) -> etsmc_core::sim::ScenarioDesc {
    use etsmc_core::sim::{AgentDesc, Recording, ScenarioDesc, preset};
    let x0 = [10.0, -7.0, 4.0, -9.0];
    let (definitions, leader) = paper_leader();
    ScenarioDesc {
        m: 1,
        t_end,
        dt,
        recording: Recording::default(),
        settle_tol: 1e-2,
        events: Default::default(),
        definitions,
        leader,
        followers: (0..4)
            .map(|i| AgentDesc {
                dynamics: vec![PAPER_DYNAMICS[i].to_string()],
                x0: vec![x0[i]],
                offset: vec![alpha[i]],
                disturbance: vec![dist.to_string()],
                trigger: None,
            })
            .collect(),
        follower_table: None,
        adjacency: Some(vec![
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ]),
        edges: None,
        pinning: vec![1.0, 1.0, 0.0, 0.0],
        law: law.into(),
        k: 15.0,
        tau: 0.5,
        trigger: preset::trigger_desc("tracking", None),
    }
}

/// The spec of a one-dimensional scenario: `graph`'s N followers, the initial states
/// `x0` and the model of `drifts` and `dist` (agents 0..=N, the leader first); law
/// `cancel`, K = 1, tau = 0.5, the periodic trigger of every step, no offsets, the
/// default recording, `settle_tol = 1e-3`. A test changes what it tests by struct update
/// (`ScenarioSpec { k: 3.0, ..spec_1d(...) }`).
pub fn spec_1d(
    graph: etsmc_core::sim::Graph,
    x0: Vec<f64>,
    drifts: Vec<etsmc_core::sim::FieldFn>,
    dist: Vec<Option<etsmc_core::sim::ForcingFn>>,
    dt: f64,
    t_end: f64,
) -> etsmc_core::sim::ScenarioSpec {
    let n = graph.len();
    etsmc_core::sim::ScenarioSpec {
        m: 1,
        t_end,
        dt,
        recording: etsmc_core::sim::Recording::default(),
        settle_tol: 1e-3,
        graph,
        law: etsmc_core::sim::Law::Cancel,
        k: 1.0,
        tau: 0.5,
        triggers: vec![etsmc_core::TriggerParams::periodic(dt).expect("a step is a period"); n]
            .into(),
        x0,
        offsets: vec![0.0; n],
        model: std::sync::Arc::new(etsmc_core::sim::FnModel::new(drifts, dist)),
    }
}

/// A scenario tree's table of `entries`, in order (the reader's input, as a parsed file).
pub fn t(entries: &[(&str, etsmc_core::sim::Value)]) -> etsmc_core::sim::Value {
    etsmc_core::sim::Value::table(entries.iter().cloned())
}

/// A float of a scenario tree.
pub fn f(x: f64) -> etsmc_core::sim::Value {
    etsmc_core::sim::Value::Float(x)
}

/// A string of a scenario tree.
pub fn s(x: &str) -> etsmc_core::sim::Value {
    etsmc_core::sim::Value::Str(x.to_string())
}
