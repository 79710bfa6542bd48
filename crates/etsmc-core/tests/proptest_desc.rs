//! Fuzzing the scenario loader (`etsmc_core::sim::ScenarioDesc::build`) with proptest.
//!
//! A valid random scenario (random N, m, graph, law, trigger) gets a few random
//! mutations from a catalogue of what users get wrong: NaN, infinities, negative and
//! huge numbers, unknown and empty names, bad expressions, lengths that do not match N
//! or m, self-loops, duplicate or out-of-range edges, foreign trigger parameters.
//! `build()` must never panic and must return Ok or an error whose `field()` is Some;
//! `check()` likewise; every scenario that builds with few steps must run without
//! panicking (Ok, or a `NonFinite` failure with its partial result).
//!
//! The default case count is modest; run long with
//! `PROPTEST_CASES=100000 cargo test --release -p etsmc-core --all-features --test proptest_desc`.
#![cfg(feature = "sim")]

use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;

use etsmc_core::sim::{
    AgentDesc, Graph, RULES, Recording, ScenarioDesc, SimError, TriggerDesc, run,
};
use proptest::prelude::*;
use proptest::test_runner::Config;

fn config() -> Config {
    // `Config::default()` takes the case count from `PROPTEST_CASES` (256 without it).
    Config {
        failure_persistence: None,
        // A hang costs HANG per shrinking step and leaves a spinning thread behind.
        max_shrink_iters: 32,
        ..Config::default()
    }
}

/// Runs with at most this many steps (times N) are carried out.
const RUN_WORK: usize = 20_000;

/// A case that takes longer than this has hung (a case takes well under 10 ms).
const HANG: Duration = Duration::from_secs(5);

// ---------------------------------------------------------------------------------------
// Valid scenarios

/// Drifts, with `@` for the state component.
const DRIFTS: &[&str] = &[
    "0",
    "-@",
    "0.1*sin(@)",
    "cos(t)",
    "-@ + u0",
    "sin(@) + cos(exp(-@*t))",
];

fn drift(m: usize, k: usize) -> Vec<String> {
    let f = DRIFTS[k % DRIFTS.len()];
    if m == 1 {
        vec![f.replace('@', "x")]
    } else {
        (0..m).map(|c| f.replace('@', &format!("x[{c}]"))).collect()
    }
}

fn trigger(rule: &str, h: f64) -> TriggerDesc {
    let params: Vec<(&str, f64)> = match rule {
        "sinha2017" => vec![
            ("g1", 0.8),
            ("g2", 0.8),
            ("c0", 1e-4),
            ("c1", 0.25),
            ("beta", 0.5),
        ],
        "periodic" => vec![("h", h)],
        "static" => vec![("c0", 0.01)],
        "relative" => vec![("delta", 0.5), ("c0", 1e-3)],
        "decaying" => vec![("c0", 1e-3), ("c1", 0.2), ("beta", 1.0)],
        _ => vec![
            ("delta", 0.5),
            ("lambda", 1.0),
            ("theta", 1.0),
            ("eta0", 0.1),
        ],
    };
    let gap = matches!(rule, "relative" | "decaying" | "dynamic");
    TriggerDesc {
        rule: rule.to_string(),
        params: params
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        signal: "sigma".to_string(),
        mode: Some(if gap { "gap" } else { "level" }.to_string()),
        min_interval: 0.0,
        max_interval: f64::INFINITY,
        own: None,
    }
}

#[derive(Debug, Clone)]
struct Shape {
    n: usize,
    m: usize,
    /// parent[i] < i + 1: follower i + 1 hears follower parent[i] (0 = the leader).
    parents: Vec<usize>,
    extra: Vec<(usize, usize, f64)>,
    dense: bool,
    law: usize,
    rule: usize,
    steps: usize,
}

fn shape() -> impl Strategy<Value = Shape> {
    (1usize..=5, 1usize..=3).prop_flat_map(|(n, m)| {
        (
            prop::collection::vec(any::<prop::sample::Index>(), n),
            prop::collection::vec((0..n, 0..n, 0.1..2.0f64), 0..4),
            any::<bool>(),
            0usize..3,
            0usize..6,
            1usize..40,
        )
            .prop_map(move |(parents, extra, dense, law, rule, steps)| Shape {
                n,
                m,
                parents: parents
                    .iter()
                    .enumerate()
                    .map(|(i, ix)| ix.index(i + 1))
                    .collect(),
                extra: extra.into_iter().filter(|(i, j, _)| i != j).collect(),
                dense,
                law,
                rule,
                steps,
            })
    })
}

fn valid(s: &Shape) -> ScenarioDesc {
    let (n, m) = (s.n, s.m);
    let mut pinning = vec![0.0; n];
    let mut a = vec![0.0; n * n];
    for (i, &p) in s.parents.iter().enumerate() {
        if p == 0 {
            pinning[i] = 1.0;
        } else {
            a[i * n + (p - 1)] = 1.0;
        }
    }
    for &(i, j, w) in &s.extra {
        a[i * n + j] = w;
    }
    let edges: Vec<(usize, usize, f64)> = (0..n * n)
        .filter(|&k| a[k] > 0.0)
        .map(|k| (k / n + 1, k % n + 1, a[k]))
        .collect();
    let dt = 1e-2;
    let agent = |k: usize| AgentDesc {
        dynamics: drift(m, k),
        x0: (0..m).map(|c| k as f64 - 2.0 + 0.5 * c as f64).collect(),
        offset: vec![0.0; m],
        disturbance: vec!["0".to_string(); m],
        trigger: None,
    };
    ScenarioDesc {
        m,
        t_end: dt * s.steps as f64,
        dt,
        recording: Recording::default(),
        settle_tol: 1e-2,
        events: Default::default(),
        definitions: vec![("u0".to_string(), "0.5*cos(t)".to_string())],
        leader: agent(3),
        followers: (0..n).map(|k| agent(k + 1)).collect(),
        follower_table: None,
        adjacency: s.dense.then(|| a.clone()),
        edges: (!s.dense).then_some(edges),
        pinning,
        law: ["paper", "cancel", "local"][s.law].to_string(),
        k: 2.0,
        tau: 0.5,
        trigger: trigger(RULES[s.rule], dt),
    }
}

// ---------------------------------------------------------------------------------------
// Mutations

fn number() -> impl Strategy<Value = f64> {
    prop::sample::select(vec![
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        -1.0,
        -1e-300,
        1e-300,
        5e-324,
        1e-12,
        0.5,
        1.0,
        2.0,
        1e12,
        1e300,
        f64::MAX,
    ])
}

fn text() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "",
        " ",
        "x",
        "x[0]",
        "x[1]",
        "x[7]",
        "t",
        "sin(",
        "1/0",
        "0/0",
        "u0",
        "v0",
        "foo(x)",
        "@",
        "((x)",
        "x^1e9",
        "exp(exp(x))",
        "1e999",
        "é",
        "paper",
        "cancel",
        "local",
        "sinha2017",
        "periodic",
        "dynamic",
        "tracking",
        "sigma",
        "level",
        "gap",
        "h",
        "c0",
        "g1",
        "eta0",
        "lambda",
        "delta",
        "beta",
        "theta",
        "c1",
        "g2",
        "bogus",
    ])
    .prop_map(str::to_string)
}

#[derive(Debug, Clone)]
enum Mutation {
    M(usize),
    TEnd(f64),
    Dt(f64),
    Every(usize),
    SettleTol(f64),
    K(f64),
    Tau(f64),
    Law(String),
    Rule(String),
    Signal(String),
    Mode(Option<String>),
    Param(String, f64),
    DropParam(usize),
    MinInterval(f64),
    MaxInterval(f64),
    FollowerTrigger(usize, String, f64),
    X0(usize, usize, f64),
    Offset(usize, usize, f64),
    Dynamics(usize, usize, String),
    Disturbance(usize, usize, String),
    TruncateX0(usize),
    ExtraDynamics(usize),
    TruncateOffset(usize),
    Pinning(usize, f64),
    PinningLen(usize),
    Weight(usize, f64),
    AdjacencyLen(usize),
    Edge(usize, usize, f64),
    BothGraphs,
    Definition(String, String),
    NoFollowers,
    DropFollower,
    CloneFollower,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let ix = || 0usize..8;
    prop_oneof![
        (0usize..5).prop_map(Mutation::M),
        number().prop_map(Mutation::TEnd),
        number().prop_map(Mutation::Dt),
        (0usize..3).prop_map(Mutation::Every),
        number().prop_map(Mutation::SettleTol),
        number().prop_map(Mutation::K),
        number().prop_map(Mutation::Tau),
        text().prop_map(Mutation::Law),
        text().prop_map(Mutation::Rule),
        text().prop_map(Mutation::Signal),
        prop::option::of(text()).prop_map(Mutation::Mode),
        (text(), number()).prop_map(|(k, v)| Mutation::Param(k, v)),
        ix().prop_map(Mutation::DropParam),
        number().prop_map(Mutation::MinInterval),
        number().prop_map(Mutation::MaxInterval),
        (ix(), text(), number()).prop_map(|(i, k, v)| Mutation::FollowerTrigger(i, k, v)),
        (ix(), ix(), number()).prop_map(|(i, c, v)| Mutation::X0(i, c, v)),
        (ix(), ix(), number()).prop_map(|(i, c, v)| Mutation::Offset(i, c, v)),
        (ix(), ix(), text()).prop_map(|(i, c, s)| Mutation::Dynamics(i, c, s)),
        (ix(), ix(), text()).prop_map(|(i, c, s)| Mutation::Disturbance(i, c, s)),
        ix().prop_map(Mutation::TruncateX0),
        ix().prop_map(Mutation::ExtraDynamics),
        ix().prop_map(Mutation::TruncateOffset),
        (ix(), number()).prop_map(|(i, v)| Mutation::Pinning(i, v)),
        ix().prop_map(Mutation::PinningLen),
        (0usize..64, number()).prop_map(|(k, v)| Mutation::Weight(k, v)),
        (0usize..40).prop_map(Mutation::AdjacencyLen),
        (ix(), ix(), number()).prop_map(|(i, j, w)| Mutation::Edge(i, j, w)),
        Just(Mutation::BothGraphs),
        (text(), text()).prop_map(|(n, s)| Mutation::Definition(n, s)),
        Just(Mutation::NoFollowers),
        Just(Mutation::DropFollower),
        Just(Mutation::CloneFollower),
    ]
}

/// `v[i % len] = value` (nothing for an empty `v`).
fn set_at<T>(v: &mut [T], i: usize, value: T) {
    if !v.is_empty() {
        let k = i % v.len();
        v[k] = value;
    }
}

/// Agent `a` modulo N + 1 (0 = the leader).
fn pick(d: &mut ScenarioDesc, a: usize) -> &mut AgentDesc {
    let n = d.followers.len();
    if n == 0 || a.is_multiple_of(n + 1) {
        &mut d.leader
    } else {
        &mut d.followers[a % (n + 1) - 1]
    }
}

fn apply(d: &mut ScenarioDesc, mutation: Mutation) {
    let n = d.followers.len();
    match mutation {
        Mutation::M(m) => d.m = m,
        Mutation::TEnd(v) => d.t_end = v,
        Mutation::Dt(v) => d.dt = v,
        Mutation::Every(e) => d.recording.every = e,
        Mutation::SettleTol(v) => d.settle_tol = v,
        Mutation::K(v) => d.k = v,
        Mutation::Tau(v) => d.tau = v,
        Mutation::Law(s) => d.law = s,
        Mutation::Rule(s) => d.trigger.rule = s,
        Mutation::Signal(s) => d.trigger.signal = s,
        Mutation::Mode(s) => d.trigger.mode = s,
        Mutation::Param(k, v) => match d.trigger.params.iter_mut().find(|p| p.0 == k) {
            Some(p) => p.1 = v,
            None => d.trigger.params.push((k, v)),
        },
        Mutation::DropParam(i) => {
            if !d.trigger.params.is_empty() {
                let k = i % d.trigger.params.len();
                d.trigger.params.remove(k);
            }
        }
        Mutation::MinInterval(v) => d.trigger.min_interval = v,
        Mutation::MaxInterval(v) => d.trigger.max_interval = v,
        Mutation::FollowerTrigger(i, k, v) => {
            if n > 0 {
                let mut t = d.trigger.clone();
                match t.params.iter_mut().find(|p| p.0 == k) {
                    Some(p) => p.1 = v,
                    None => t.params.push((k, v)),
                }
                d.followers[i % n].trigger = Some(t);
            }
        }
        Mutation::X0(a, c, v) => set_at(&mut pick(d, a).x0, c, v),
        Mutation::Offset(a, c, v) => set_at(&mut pick(d, a).offset, c, v),
        Mutation::Dynamics(a, c, s) => set_at(&mut pick(d, a).dynamics, c, s),
        Mutation::Disturbance(a, c, s) => set_at(&mut pick(d, a).disturbance, c, s),
        Mutation::TruncateX0(a) => {
            pick(d, a).x0.pop();
        }
        Mutation::ExtraDynamics(a) => pick(d, a).dynamics.push("0".to_string()),
        Mutation::TruncateOffset(a) => {
            pick(d, a).offset.pop();
        }
        Mutation::Pinning(i, v) => set_at(&mut d.pinning, i, v),
        Mutation::PinningLen(len) => d.pinning.resize(len, 1.0),
        Mutation::Weight(k, v) => {
            if let Some(a) = d.adjacency.as_mut() {
                set_at(a, k, v);
            }
            if let Some(e) = d.edges.as_mut()
                && !e.is_empty()
            {
                let len = e.len();
                e[k % len].2 = v;
            }
        }
        Mutation::AdjacencyLen(len) => d.adjacency.get_or_insert_with(Vec::new).resize(len, 0.5),
        Mutation::Edge(i, j, w) => d.edges.get_or_insert_with(Vec::new).push((i, j, w)),
        Mutation::BothGraphs => {
            d.adjacency.get_or_insert_with(|| vec![0.0; n * n]);
            d.edges.get_or_insert_with(Vec::new);
        }
        Mutation::Definition(name, src) => d.definitions.push((name, src)),
        Mutation::NoFollowers => d.followers.clear(),
        Mutation::DropFollower => {
            d.followers.pop();
        }
        Mutation::CloneFollower => {
            if let Some(f) = d.followers.first().cloned() {
                d.followers.push(f);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Properties

fn field_is_named(err: &SimError) -> Result<(), TestCaseError> {
    let field = err.field();
    prop_assert!(field.is_some(), "no field: {err}");
    prop_assert!(!field.unwrap().is_empty(), "empty field: {err}");
    Ok(())
}

/// [`build_and_maybe_run`] on a thread of its own: a case that takes longer than
/// [`HANG`] fails (as a hang) instead of stalling the whole test. The stuck thread is
/// left behind.
fn within_time(d: &ScenarioDesc) -> Result<(), TestCaseError> {
    let (tx, rx) = std::sync::mpsc::channel();
    let desc = d.clone();
    std::thread::spawn(move || {
        let _ = tx.send(build_and_maybe_run(&desc));
    });
    match rx.recv_timeout(HANG) {
        Ok(outcome) => outcome,
        Err(RecvTimeoutError::Timeout) => Err(TestCaseError::fail(format!(
            "no answer within {HANG:?} (a hang in build, check or run): {d:?}"
        ))),
        // The thread panicked: report its panic as the failure.
        Err(RecvTimeoutError::Disconnected) => Err(TestCaseError::fail(format!("panicked: {d:?}"))),
    }
}

fn build_and_maybe_run(d: &ScenarioDesc) -> Result<(), TestCaseError> {
    let check = d.check();
    match d.build() {
        Err(err) => {
            field_is_named(&err)?;
            prop_assert!(
                matches!(
                    err,
                    SimError::Config { .. }
                        | SimError::Expression { .. }
                        | SimError::Unreachable { .. }
                ),
                "build failed with a run error: {err}"
            );
            // check() reports an unreachable graph instead of failing; otherwise it agrees.
            match (&err, &check) {
                (SimError::Unreachable { .. }, Ok(report)) => prop_assert!(!report.reachable),
                (_, Err(e)) => field_is_named(e)?,
                (_, Ok(_)) => prop_assert!(false, "build failed ({err}) but check passed"),
            }
        }
        Ok(scenario) => {
            prop_assert!(
                check.is_ok(),
                "build passed but check failed: {:?}",
                check.err()
            );
            if scenario.steps() * (scenario.followers() + 1) <= RUN_WORK
                && let Err(failure) = run(&scenario)
            {
                prop_assert!(
                    matches!(failure.error, SimError::NonFinite { .. }),
                    "run failed with {}",
                    failure.error
                );
                prop_assert!(failure.partial.steps <= scenario.steps());
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn valid_scenarios_build_and_run(s in shape()) {
        let d = valid(&s);
        let scenario = d.build().unwrap_or_else(|e| panic!("{d:?}: {e}"));
        prop_assert_eq!(scenario.steps(), s.steps);
        within_time(&d)?;
    }

    #[test]
    fn mutated_scenarios_never_panic(s in shape(), mutations in prop::collection::vec(mutation(), 1..4)) {
        let mut d = valid(&s);
        for m in mutations {
            apply(&mut d, m);
        }
        within_time(&d)?;
    }
}

/// Found by `valid_scenarios_build_and_run`: a reachable graph (a star from follower 1
/// plus one edge) whose Laplacian (lower triangular, eigenvalue 1 three times) makes
/// nalgebra's Schur iteration loop forever, so `Graph::report` (and `ScenarioDesc::check`,
/// Python's `Scenario.check()`, `etsmc check`) never returns.
#[test]
fn report_returns_for_a_defective_laplacian() {
    let w = 1.0639499001272905;
    let edges = [
        (2, 1, 1.0),
        (3, 1, 1.0),
        (4, 1, 1.0),
        (5, 1, w),
        (5, 2, 1.0),
    ];
    let graph = Graph::from_edges(5, &edges, &[1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(graph.report(None));
    });
    let report = rx
        .recv_timeout(HANG)
        .expect("Graph::report did not return within 5 s");
    assert!(report.reachable);
    // eig(L) = {0, 1, 1, 1, 1 + w} (L is triangular), or not computed with a warning.
    if !report.eig_l.is_empty() {
        let mut re: Vec<f64> = report.eig_l.iter().map(|z| z.0).collect();
        re.sort_by(f64::total_cmp);
        for (got, want) in re.iter().zip([0.0, 1.0, 1.0, 1.0, 1.0 + w]) {
            assert!((got - want).abs() < 1e-4, "{re:?}");
        }
    } else {
        assert!(report.warnings.iter().any(|m| m.contains("eig")));
    }
}
