//! A sweep steps the runs of one model together (the agents of one kind in all of them
//! lanes of one program). Each run must give the same bytes as the same scenario run
//! alone: trajectory, event log and summary, whatever else is in its batch (other gains,
//! triggers, initial states, laws, graphs and end times, runs that fail, runs of another
//! model) and whatever the thread count (1 and 3).
#![cfg(feature = "sim")]

mod common;

use std::sync::atomic::AtomicBool;

use etsmc_core::sim::{ScenarioDesc, SimError, SimOutput, preset, run, sweep};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(q: usize, a: &SimOutput, b: &SimOutput) {
    assert_eq!(a.steps, b.steps, "run {q}: steps");
    let (ta, tb) = (
        a.trajectory.as_ref().unwrap(),
        b.trajectory.as_ref().unwrap(),
    );
    assert_eq!(ta.len(), tb.len(), "run {q}: rows");
    assert_eq!(bits(&ta.t), bits(&tb.t), "run {q}: t");
    for c in 0..a.m {
        for (name, x, y) in [
            ("x", &ta.x[c], &tb.x[c]),
            ("e", &ta.e[c], &tb.e[c]),
            ("sigma", &ta.sigma[c], &tb.sigma[c]),
            ("u", &ta.u[c], &tb.u[c]),
        ] {
            assert_eq!(bits(x), bits(y), "run {q}: {name}[{c}]");
        }
    }
    let (ea, eb) = (a.events.as_ref().unwrap(), b.events.as_ref().unwrap());
    assert!(
        ea.len() > a.n,
        "run {q}: triggers fire after the first sample"
    );
    assert_eq!(ea.agent, eb.agent, "run {q}: event agents");
    assert_eq!(ea.step, eb.step, "run {q}: event steps");
    assert_eq!(bits(&ea.s), bits(&eb.s), "run {q}: event signals");
    // Debug text: equal NaNs (e.g. a settling time never reached) compare equal.
    assert_eq!(
        format!("{:?}", a.summary),
        format!("{:?}", b.summary),
        "run {q}: summary"
    );
}

/// The paper's example over 0.6 s with the run's numbers changed by `q`.
fn paper_run(q: usize) -> ScenarioDesc {
    let mut d = common::paper_desc(
        ["paper", "cancel", "local"][q % 3],
        "0.3*sin(pi^2*t^2)",
        [2.0, 4.0, -2.0, -4.0],
        0.6,
        1e-3,
    );
    if d.law == "local" {
        // The local law's trigger sees the sliding variable (not every follower is pinned).
        d.trigger = preset::trigger_desc("sigma", Some("gap"));
    }
    d.k = 5.0 + 1.5 * q as f64;
    d.tau = 0.3 + 0.01 * q as f64;
    d.followers[q % 4].x0[0] += q as f64;
    d.followers[(q + 1) % 4].offset[0] -= 0.5 * q as f64;
    if q % 4 == 1 {
        d.pinning = vec![1.0, 0.5, 0.0, 0.25];
    }
    if q % 5 == 2 {
        d.t_end = 0.35; // ends early: leaves the batch
    }
    for p in &mut d.trigger.params {
        if p.0 == "c0" {
            p.1 *= 1.0 + 0.1 * q as f64;
        }
    }
    d
}

fn alone(d: &ScenarioDesc) -> Result<SimOutput, SimError> {
    run(&d.build().unwrap()).map_err(|f| f.error)
}

fn check_sweep(descs: &[ScenarioDesc]) {
    let stop = AtomicBool::new(false);
    let alone: Vec<_> = descs.iter().map(alone).collect();
    for threads in [Some(1), Some(3)] {
        let all = sweep(descs, threads, &stop);
        assert_eq!(all.len(), descs.len());
        for (q, (got, want)) in all.iter().zip(&alone).enumerate() {
            match (got.as_ref().unwrap(), want) {
                (Ok(a), Ok(b)) => assert_same(q, a, b),
                // Debug text: a NaN value in the error compares equal.
                (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "run {q}"),
                (a, b) => panic!("run {q}: {a:?} in the sweep, {b:?} alone"),
            }
        }
    }
}

#[test]
fn a_batch_of_paper_runs_equals_each_run_alone() {
    // 34 runs: more than two windows (of 16 runs, or of 12 on 3 threads), so batches of
    // several sizes.
    let descs: Vec<ScenarioDesc> = (0..34).map(paper_run).collect();
    check_sweep(&descs);
}

#[test]
fn runs_whose_leaders_differ_or_are_disturbed_equal_each_run_alone() {
    // A batch whose runs' leaders are the same is stepped with one leader for all (its
    // values copied to the others); these batches hold leaders that start apart (every
    // third run's), and, in a second model, a disturbed leader the same in every run.
    let mut apart: Vec<ScenarioDesc> = (0..20).map(paper_run).collect();
    for (q, d) in apart.iter_mut().enumerate() {
        d.leader.x0[0] += 0.25 * (q % 3) as f64;
    }
    check_sweep(&apart);
    let disturbed: Vec<ScenarioDesc> = (0..20)
        .map(|q| {
            let mut d = paper_run(q);
            d.leader.disturbance = vec!["0.2*cos(3*t)".into()];
            d
        })
        .collect();
    check_sweep(&disturbed);
}

#[test]
fn runs_of_other_models_in_the_sweep_run_on_their_own_and_agree() {
    let mut descs: Vec<ScenarioDesc> = (0..12).map(paper_run).collect();
    // A different definition and a different follower: two other models, interleaved.
    descs[3].definitions[0].1 = "2*cos(0.1*pi*t)/(1 + exp(-2*t))".into();
    descs[7].followers[2].dynamics[0] = "0.5*sin(x)".into();
    descs[8].followers[2].dynamics[0] = "0.5*sin(x)".into();
    check_sweep(&descs);
}

#[test]
fn runs_that_share_their_triggers_equal_each_run_alone() {
    // A gain sweep of the undisturbed example (the batch computes the time-only
    // thresholds once for the runs with the first run's triggers and copies no tick
    // disturbances), with runs of other triggers among them and the first run ending
    // early (its triggers stay the batch's reference).
    let descs: Vec<ScenarioDesc> = (0..20)
        .map(|q| {
            let mut d = common::paper_desc("paper", "0", [0.0; 4], 0.4, 1e-3);
            d.k = 5.0 + 1.25 * q as f64;
            if q == 0 {
                d.t_end = 0.2;
            }
            if q % 6 == 5 {
                for p in &mut d.trigger.params {
                    if p.0 == "beta" {
                        p.1 *= 0.5;
                    }
                }
            }
            d
        })
        .collect();
    check_sweep(&descs);
}

/// Followers with `log(x)` in their dynamics: a run whose follower starts at a negative
/// state fails at its first step (NaN), the others run on.
fn log_run(q: usize) -> ScenarioDesc {
    let mut d = common::paper_desc("cancel", "0", [0.0; 4], 0.5, 1e-3);
    d.definitions.clear();
    d.leader.dynamics = vec!["0".into()];
    d.leader.x0 = vec![5.0];
    for (i, f) in d.followers.iter_mut().enumerate() {
        f.dynamics = vec!["0.1*log(x)".into()];
        f.x0 = vec![4.0 + 0.1 * (i + q) as f64];
    }
    if q % 3 == 1 {
        d.followers[2].x0 = vec![-1.0];
    }
    d
}

#[test]
fn a_run_that_fails_in_a_batch_fails_as_alone_and_the_others_are_kept() {
    let descs: Vec<ScenarioDesc> = (0..9).map(log_run).collect();
    let stop = AtomicBool::new(false);
    let all = sweep(&descs, Some(1), &stop);
    for (q, got) in all.iter().enumerate() {
        let got = got.as_ref().unwrap();
        if q % 3 == 1 {
            let err = got.as_ref().unwrap_err();
            assert!(
                matches!(err, SimError::NonFinite { agent: 3, .. }),
                "run {q}: {err:?}"
            );
        } else {
            assert!(got.is_ok(), "run {q}: {got:?}");
        }
    }
    check_sweep(&descs);
}

#[test]
fn a_stopped_batch_returns_no_run() {
    let descs: Vec<ScenarioDesc> = (0..6).map(paper_run).collect();
    let all = sweep(&descs, Some(1), &AtomicBool::new(true));
    assert!(all.iter().all(|r| r.is_none()));
}

/// Runs too long for the event log's u32 indices are refused in a sweep batch as they
/// are alone (a `Config` error on `simulation.record` before any step), not run with
/// indices that wrap; the same runs without the log are not refused.
#[test]
fn a_batch_refuses_runs_too_long_for_the_event_log() {
    use etsmc_core::sim::{LOG_STEPS_MAX, Recording};
    let long = |k: f64, events: bool| {
        let mut d = common::paper_desc("paper", "0", [0.0; 4], 5.0, 1e-9);
        d.k = k;
        d.recording = Recording {
            every: 1,
            trajectory: false,
            events,
        };
        d
    };
    assert!(5.0 / 1e-9 > LOG_STEPS_MAX as f64);
    let stop = AtomicBool::new(false);
    let out = sweep(&[long(5.0, true), long(6.0, true)], Some(1), &stop);
    assert_eq!(out.len(), 2);
    for (q, r) in out.iter().enumerate() {
        match r {
            Some(Err(SimError::Config { field, .. })) => {
                assert_eq!(field.to_string(), "simulation.record", "run {q}")
            }
            other => panic!(
                "run {q}: expected the refusal, got {:?}",
                other.as_ref().map(|r| r.is_ok())
            ),
        }
    }
    // The refusal is the log's: stopped at once, the same runs without it start.
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let out = sweep(&[long(5.0, false), long(6.0, false)], Some(1), &stop);
    for (q, r) in out.iter().enumerate() {
        assert!(
            matches!(r, Some(Err(SimError::Interrupted { .. })) | None),
            "run {q}: {:?}",
            r.as_ref().map(|r| r.as_ref().err().map(|e| e.to_string()))
        );
    }
}
