//! A non-finite state names the agent whose own expression caused it (README,
//! "Reliability"), also under a centralized law, where every control uses every agent's
//! drift and one follower's NaN reaches all followers within the step: in a single run,
//! in a sweep's batch, and in a located run.
#![cfg(feature = "sim")]

mod common;

use std::sync::atomic::AtomicBool;

use etsmc_core::sim::{Events, Located, ScenarioDesc, SimError, preset, run, sweep};

/// The paper's example (`x0 = 10, -7, 4, -9`) with follower `broken`'s dynamics replaced:
/// `log(x - 10)` is NaN at every state below 10, so at `t = 0` for followers 2, 3 and 4.
fn broken(law: &str, broken: usize, dynamics: &str) -> ScenarioDesc {
    let mut d = common::paper_desc(law, "0", [0.0; 4], 0.05, 1e-3);
    if law == "local" {
        // Followers 3 and 4 are not pinned: they trigger on sigma.
        d.trigger = preset::trigger_desc("sigma", None);
    }
    d.followers[broken - 1].dynamics = vec![dynamics.to_string()];
    d
}

/// The agent a failure names and its message.
fn blamed(error: &SimError) -> (usize, String) {
    assert!(
        matches!(error, SimError::NonFinite { value, .. } if value.is_nan()),
        "{error}"
    );
    blamed_any(error)
}

/// [`blamed`] for any non-finite value.
fn blamed_any(error: &SimError) -> (usize, String) {
    match error {
        SimError::NonFinite { agent, .. } => (*agent, error.to_string()),
        other => panic!("not a non-finite state: {other}"),
    }
}

#[test]
fn the_follower_whose_dynamics_fail_is_named_under_every_law() {
    for law in ["paper", "cancel", "local"] {
        for i in [2, 3] {
            let sc = broken(law, i, "log(x - 10)").build().unwrap();
            let (agent, message) = blamed(&run(&sc).unwrap_err().error);
            assert_eq!(agent, i, "{law}: {message}");
            let field = format!("follower {i}, followers[{i}].dynamics = \"log(x - 10)\"");
            assert!(message.contains(&field), "{law}: {message}");
            assert!(
                message.contains("gives NaN at t = 0 from a finite state"),
                "{message}"
            );
            // The cause is known: no caveat that it may be another agent's.
            assert!(!message.contains("may be another agent's"), "{message}");
        }
    }
}

#[test]
fn a_failing_definition_is_shown_with_the_dynamics_that_use_it() {
    for law in ["paper", "local"] {
        let mut d = broken(law, 2, "0.5*q + 1");
        d.definitions.push(("q".into(), "w - 1".into()));
        d.definitions.push(("w".into(), "log(x - 10)".into()));
        let (agent, message) = blamed(&run(&d.build().unwrap()).unwrap_err().error);
        assert_eq!(agent, 2, "{message}");
        let shown = "followers[2].dynamics = \"0.5*q + 1\" \
                     (definitions.q = \"w - 1\", definitions.w = \"log(x - 10)\")";
        assert!(message.contains(shown), "{message}");
        // The leader's own definition u0 is not among them.
        assert!(!message.contains("definitions.u0"), "{message}");
    }
}

#[test]
fn a_stage_time_failure_is_found_at_its_stage() {
    // Finite at t = 0 and at every state; infinite at t = 0.0105, the middle stage of the
    // step from 0.010 to 0.011 (dt = 1e-3).
    let sc = broken("paper", 3, "1/(t - 0.0105)").build().unwrap();
    let error = run(&sc).unwrap_err().error;
    let SimError::NonFinite { agent, t, .. } = error else {
        panic!("{error}");
    };
    assert_eq!(agent, 3, "{error}");
    assert!((t - 0.011).abs() < 1e-12, "{error}");
    assert!(
        error.to_string().contains("gives inf at t = 0.0105"),
        "{error}"
    );
}

#[test]
fn a_sweep_batch_names_the_failing_follower_of_each_run() {
    // Runs of one model (they differ in K) step together as one batch.
    let descs: Vec<ScenarioDesc> = [10.0, 15.0, 20.0]
        .iter()
        .map(|&k| ScenarioDesc {
            k,
            ..broken("paper", 3, "log(x - 10)")
        })
        .collect();
    for result in sweep(&descs, Some(1), &AtomicBool::new(false)) {
        let error = result.unwrap().unwrap_err();
        let (agent, message) = blamed(&error);
        assert_eq!(agent, 3, "{message}");
        assert!(
            message.contains("followers[3].dynamics = \"log(x - 10)\""),
            "{message}"
        );
    }
}

#[test]
fn a_located_run_names_the_failing_follower() {
    let sc = broken("paper", 2, "log(x - 10)").build().unwrap();
    let sc = sc
        .with_events(Events::Located(Located::defaults(1e-3)))
        .unwrap();
    let (agent, message) = blamed(&run(&sc).unwrap_err().error);
    assert_eq!(agent, 2, "{message}");
    assert!(
        message.contains("followers[2].dynamics = \"log(x - 10)\""),
        "{message}"
    );
}

#[test]
fn a_leader_that_overflows_is_named_under_a_centralized_law() {
    // v0 = 1e300 at x0 = 1 (finite); the midpoint stage state 1 + 5e-4 * 1e300 is finite
    // and its v0 = (5e296)^2 * 1e300 overflows: the leader's own drift, at t = 0.0005.
    let mut d = broken("paper", 1, "0.1*sin(x)");
    d.leader.dynamics = vec!["x^2*1e300".into()];
    d.leader.x0 = vec![1.0];
    let (agent, message) = blamed_any(&run(&d.build().unwrap()).unwrap_err().error);
    assert_eq!(agent, 0, "{message}");
    let shown = "the leader (agent 0), leader.dynamics = \"x^2*1e300\" gives inf at t = 0.0005";
    assert!(message.contains(shown), "{message}");
}

#[test]
fn a_failing_disturbance_is_named_as_the_disturbance() {
    // log(t - 1) is NaN before t = 1: at t = 0 already.
    let mut d = broken("paper", 3, "0.1*sin(x)");
    d.followers[2].disturbance = vec!["log(t - 1)".into()];
    let (agent, message) = blamed(&run(&d.build().unwrap()).unwrap_err().error);
    assert_eq!(agent, 3, "{message}");
    let shown = "follower 3, followers[3].disturbance = \"log(t - 1)\" gives NaN at t = 0;";
    assert!(message.contains(shown), "{message}");
}
