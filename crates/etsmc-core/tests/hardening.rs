//! Hardening, second round: bounded thread counts, prompt stops (no summary built for
//! a stopped run, a stoppable factorization of H), expression size limits enforced
//! while reading, lambda_2 reported as absent instead of NaN, u64 event indices, short
//! messages for huge step counts.
#![cfg(feature = "sim")]

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use etsmc_core::expr::ExprSet;
use etsmc_core::sim::{
    EIGEN_LIMIT, FieldFn, FnModel, ForcingFn, Graph, Law, MAX_THREADS, PARALLEL_MIN, Recording,
    Scenario, ScenarioSpec, SimError, run, run_with,
};
use etsmc_core::{SignalKind, SignalMode, TriggerParams};

/// Followers on a chain (i + 1 hears i), follower 1 pinned; a simple drift.
fn spec(n: usize, law: Law, t_end: f64, dt: f64) -> ScenarioSpec {
    let edges: Vec<(usize, usize, f64)> = (1..n).map(|i| (i + 1, i, 1.0)).collect();
    let mut pin = vec![0.0; n];
    pin[0] = 1.0;
    let graph = Graph::from_edges(n, &edges, &pin).unwrap();
    let drifts: Vec<FieldFn> = (0..=n)
        .map(|_| {
            Box::new(|t: f64, x: &[f64], out: &mut [f64]| out[0] = t.cos() + 0.2 * x[0].sin())
                as FieldFn
        })
        .collect();
    let dist: Vec<Option<ForcingFn>> = (0..=n).map(|_| None).collect();
    let trigger = TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap();
    ScenarioSpec {
        m: 1,
        t_end,
        dt,
        recording: Recording::default(),
        settle_tol: 1e-2,
        graph,
        law,
        k: 3.0,
        tau: 0.5,
        triggers: vec![trigger; n].into(),
        x0: (0..=n).map(|q| (q % 7) as f64 - 3.0).collect(),
        offsets: vec![0.0; n],
        model: Arc::new(FnModel::new(drifts, dist)),
    }
}

fn scenario(n: usize, law: Law, t_end: f64, dt: f64) -> Scenario {
    Scenario::new(spec(n, law, t_end, dt)).unwrap()
}

#[test]
fn thread_counts_above_the_limit_are_capped() {
    assert_eq!(MAX_THREADS, 1024);
    let sc = scenario(PARALLEL_MIN, Law::Local, 3e-3, 1e-3);
    // Without the cap this asks rayon for 2^40 threads (and never returns).
    let huge = run_with(&sc, Some(1 << 40), &AtomicBool::new(false)).unwrap();
    // Debug prints every f64 exactly (and NaN as NaN, which `==` would not match).
    let same = format!("{huge:?}") == format!("{:?}", run(&sc).unwrap());
    assert!(same, "capped parallel run differs from the sequential one");
}

#[test]
fn a_stopped_run_returns_without_building_the_summary() {
    let sc = scenario(10, Law::Local, 1.0, 1e-3);
    let fail = run_with(&sc, Some(1), &AtomicBool::new(true)).unwrap_err();
    assert!(matches!(fail.error, SimError::Interrupted { t } if t == 0.0));
    // The recorded columns are handed back as they are (moved, not computed)...
    assert_eq!(fail.partial.events.as_ref().unwrap().len(), 10);
    assert_eq!(fail.partial.trajectory.as_ref().unwrap().len(), 11);
    // ...but no summary is built (it sorts every inter-event time).
    assert!(fail.partial.summary.agent.is_empty());
    assert_eq!(fail.partial.steps, 0);
}

#[test]
fn a_failed_run_still_has_its_summary() {
    // Only a stop skips the summary: a blow-up keeps it.
    let mut s = spec(3, Law::Local, 1.0, 1e-3);
    let drifts: Vec<FieldFn> = (0..=3)
        .map(|a| {
            Box::new(move |t: f64, _: &[f64], out: &mut [f64]| {
                out[0] = if a == 2 && t > 0.01 { f64::NAN } else { 0.0 }
            }) as FieldFn
        })
        .collect();
    s.model = Arc::new(FnModel::new(drifts, (0..=3).map(|_| None).collect()));
    let fail = run(&Scenario::new(s).unwrap()).unwrap_err();
    assert!(matches!(fail.error, SimError::NonFinite { .. }));
    assert_eq!(fail.partial.summary.agent, [1, 2, 3]);
}

#[test]
fn a_stop_during_the_factorization_of_h_ends_it() {
    for law in [Law::Paper, Law::Cancel] {
        let sc = scenario(50, law, 1.0, 1e-3);
        let fail = run_with(&sc, Some(1), &AtomicBool::new(true)).unwrap_err();
        assert!(matches!(fail.error, SimError::Interrupted { t } if t == 0.0));
        // Stopped before the initial sample: nothing recorded yet.
        assert_eq!(fail.partial.steps, 0);
        assert!(fail.partial.events.is_none() && fail.partial.trajectory.is_none());
        assert!(fail.partial.summary.agent.is_empty());
    }
}

#[test]
fn a_stop_from_another_thread_lands_inside_a_long_factorization() {
    // A dense LU of 2000 x 2000 is ~5e9 flops (seconds here); the stop comes after 50 ms,
    // long before it ends, and the run comes back stopped before the initial sample.
    let sc = scenario(2000, Law::Paper, 1.0, 1e-3);
    let stop = AtomicBool::new(false);
    let fail = std::thread::scope(|s| {
        let run = s.spawn(|| run_with(&sc, Some(1), &stop));
        std::thread::sleep(Duration::from_millis(50));
        stop.store(true, Ordering::Relaxed);
        run.join().unwrap()
    })
    .unwrap_err();
    assert!(matches!(fail.error, SimError::Interrupted { .. }));
    assert_eq!(fail.partial.steps, 0);
    assert!(
        fail.partial.events.is_none(),
        "the factorization was not stopped"
    );
}

#[test]
fn event_indices_are_u64() {
    let out = run(&scenario(3, Law::Local, 0.01, 1e-3)).unwrap();
    let k: &Vec<u64> = &out.events.as_ref().unwrap().k;
    assert_eq!(k[..3], [0, 0, 0]);
}

#[test]
fn huge_step_counts_are_written_in_scientific_notation() {
    let err = Scenario::new(spec(2, Law::Local, 1e300, 1e-3))
        .err()
        .unwrap();
    let text = err.to_string();
    assert_eq!(err.field().as_deref(), Some("simulation.dt"));
    assert!(text.contains("1e303 steps"), "{text}");
    assert!(text.len() < 120, "{text}");
    let err = Scenario::new(spec(2, Law::Local, 1.0, 1e308))
        .err()
        .unwrap();
    let text = err.to_string();
    assert!(text.contains("got 1e308"), "{text}");
    assert!(text.len() < 120, "{text}");
    // Ordinary numbers are written as before.
    let err = Scenario::new(spec(2, Law::Local, 100.0, -1.0))
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "simulation.dt: must be finite, > 0 and <= t_end = 100, got -1"
    );
}

#[test]
fn lambda2_is_absent_not_nan_above_the_eigen_limit() {
    let ring = |n: usize| {
        let mut edges: Vec<(usize, usize, f64)> = (1..n).map(|i| (i + 1, i, 1.0)).collect();
        edges.push((1, n, 1.0));
        let mut pin = vec![0.0; n];
        pin[0] = 1.0;
        Graph::from_edges(n, &edges, &pin).unwrap()
    };
    let at = ring(EIGEN_LIMIT).report(None);
    assert_eq!(at.eig_l.len(), EIGEN_LIMIT);
    let l2 = at.lambda2.unwrap();
    let want = 1.0 - (2.0 * std::f64::consts::PI / EIGEN_LIMIT as f64).cos();
    assert!((l2 - want).abs() < 1e-9, "{l2} vs {want}");
    let above = ring(EIGEN_LIMIT + 1).report(Some(0.5));
    assert_eq!(above.lambda2, None);
    assert!(above.eig_l.is_empty());
    assert_eq!(above.warnings.len(), 1, "{:?}", above.warnings);
    let why = &above.warnings[0];
    assert!(
        why.contains("not computed")
            && why.contains(&EIGEN_LIMIT.to_string())
            && why.contains("O(N^3)")
    );
    // One follower: no second eigenvalue.
    assert_eq!(
        Graph::from_edges(1, &[], &[1.0])
            .unwrap()
            .report(None)
            .lambda2,
        None
    );
}

#[test]
fn oversized_expressions_are_refused_before_they_are_read() {
    let mut set = ExprSet::new(1, &[]).unwrap();
    // 50 MB: refused by its length alone.
    let huge = "x+".repeat(25_000_000) + "x";
    let err = set.add("followers[1].dynamics", &huge).unwrap_err();
    assert_eq!(err.field, "followers[1].dynamics");
    assert_eq!(err.column, 1);
    assert!(err.message.contains("50000001 bytes"), "{}", err.message);
    assert!(
        err.message.contains("limit of 1048576 bytes"),
        "{}",
        err.message
    );
    // Under 1 MiB but 600,001 tokens: refused at the first token over 262,144.
    let many = "1+".repeat(300_000) + "1";
    let err = set.add("leader.dynamics", &many).unwrap_err();
    assert!(
        err.message.contains("more than 262144 tokens"),
        "{}",
        err.message
    );
    assert_eq!(err.column, 262_145);
    // A definition is a source too.
    let err = ExprSet::new(1, &[("a".into(), many)]).unwrap_err();
    assert_eq!(err.field, "definitions.a");
    assert!(err.message.contains("tokens"));
    // The set still works.
    let id = set.add("f", "2*x").unwrap();
    assert_eq!(set.eval(id, 0.0, &[1.5], &[]), 3.0);
}
