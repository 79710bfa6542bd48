//! The event log's grid columns: `step` is the grid index of `t` and `iet_steps` the
//! distance in steps to the follower's previous event, recomputed here from the log's own
//! rows, under the centralized and the local law.
#![cfg(feature = "sim")]

use std::collections::HashMap;

use etsmc_core::sim::preset::{Case, sinha2017};
use etsmc_core::sim::{EventLog, Law, Scenario, run};
use etsmc_core::{SignalKind, SignalMode, TriggerParams};

fn events(law: Law, trigger: Option<TriggerParams<f64>>) -> (EventLog, f64) {
    let mut spec = sinha2017(Case::Nominal);
    spec.t_end = 1.0;
    spec.dt = 1e-3;
    spec.law = law;
    if let Some(p) = trigger {
        spec.triggers = vec![p; spec.triggers.len()].into();
    } else if law == Law::Local {
        // Not every follower is pinned: the local law's triggers watch sigma.
        let sigma = |p: &TriggerParams<f64>| p.with_signal(SignalKind::Sigma, SignalMode::Level);
        spec.triggers = spec
            .triggers
            .iter()
            .map(|p| sigma(p).unwrap())
            .collect::<Vec<_>>()
            .into();
    }
    let dt = spec.dt;
    let out = run(&Scenario::new(spec).unwrap()).unwrap();
    (out.events.unwrap(), dt)
}

/// Checks every row against the previous event of the same follower.
fn check(ev: &EventLog, dt: f64) {
    assert_eq!(ev.step.len(), ev.len());
    assert_eq!(ev.iet_steps.len(), ev.len());
    let mut last: HashMap<u32, (u64, f64)> = HashMap::new();
    for q in 0..ev.len() {
        // The harness computes t_k = k dt, never accumulated: the same product.
        assert_eq!(
            ev.t[q].to_bits(),
            (ev.step[q] as f64 * dt).to_bits(),
            "row {q}"
        );
        match last.insert(ev.agent[q], (ev.step[q], ev.t[q])) {
            None => {
                assert_eq!((ev.k[q], ev.step[q], ev.iet_steps[q]), (0, 0, 0));
                assert!(ev.iet[q].is_nan());
            }
            Some((step, t)) => {
                assert!(ev.step[q] > step);
                assert_eq!(ev.iet_steps[q], ev.step[q] - step, "row {q}");
                assert_eq!(ev.iet[q], ev.t[q] - t);
            }
        }
    }
}

#[test]
fn step_and_iet_steps_follow_the_grid() {
    for law in [Law::Paper, Law::Cancel, Law::Local] {
        let (ev, dt) = events(law, None);
        assert!(ev.len() > 400, "{law:?}: the paper's rule fires often");
        check(&ev, dt);
    }
}

#[test]
fn periodic_events_are_h_over_dt_steps_apart() {
    // periodic(h = 0.01) on dt = 1e-3 over 1 s: steps 0, 10, ..., 1000 for each follower.
    let (ev, dt) = events(Law::Cancel, Some(TriggerParams::periodic(0.01).unwrap()));
    check(&ev, dt);
    assert_eq!(ev.len(), 4 * 101);
    for q in 0..ev.len() {
        assert_eq!(ev.step[q], 10 * ev.k[q]);
        assert_eq!(ev.iet_steps[q], if ev.k[q] == 0 { 0 } else { 10 });
    }
    // The float iet of the same 10 steps takes several values; iet_steps one.
    let mut distinct: Vec<u64> = ev
        .iet
        .iter()
        .filter(|v| !v.is_nan())
        .map(|v| v.to_bits())
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() > 1, "{distinct:?}");
}
