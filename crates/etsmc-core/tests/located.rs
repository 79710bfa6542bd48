//! Located events against closed forms and a fine sampled run (README, "Sampled or
//! located events").
#![cfg(feature = "sim")]

mod common;

use std::sync::atomic::AtomicBool;

use etsmc_core::sim::{
    EventLog, Events, FieldFn, ForcingFn, Graph, Located, Method, OnZeno, Scenario, ScenarioSpec,
    SimError, run, run_with,
};
use etsmc_core::{Reason, SignalKind, SignalMode, TriggerParams};

/// One follower `x' = -a x + u + d(t)`, pinned, no neighbours, a constant leader at
/// `leader`; law `cancel` (so `u = a x_k - K |e_k|^tau sign(e_k)`, H = 1).
#[allow(clippy::too_many_arguments)]
fn scalar(
    a: f64,
    leader: f64,
    x0: f64,
    k: f64,
    trigger: TriggerParams<f64>,
    dt: f64,
    t_end: f64,
    d: Option<ForcingFn>,
) -> Scenario {
    let graph = Graph::from_edges(1, &[], &[1.0]).unwrap();
    let drifts: Vec<FieldFn> = vec![
        Box::new(|_, _, out| out.fill(0.0)),
        Box::new(move |_, x, out| out[0] = -a * x[0]),
    ];
    Scenario::new(ScenarioSpec {
        k,
        triggers: vec![trigger].into(),
        ..common::spec_1d(graph, vec![leader, x0], drifts, vec![None, d], dt, t_end)
    })
    .unwrap()
}

fn tight(dt: f64) -> Located {
    Located {
        rtol: 1e-12,
        atol: 1e-13,
        event_tol: 1e-12,
        ..Located::defaults(dt)
    }
}

fn located(sc: Scenario, p: Located) -> Scenario {
    sc.with_events(Events::Located(p)).unwrap()
}

fn events(sc: &Scenario) -> EventLog {
    run(sc).unwrap().events.unwrap()
}

fn static_gap(c: f64) -> TriggerParams<f64> {
    TriggerParams::static_threshold(c)
        .unwrap()
        .with_signal(SignalKind::Tracking, SignalMode::Gap)
        .unwrap()
}

/// The event times of the scalar follower in closed form: between events
/// `x(t) = u/a + (x_k - u/a) e^{-a (t - t_k)}`, so the gap reaches `c` after
/// `tau = -ln(1 - c / |u/a - x_k|) / a` (no event when `c >= |u/a - x_k|`).
fn closed_form_times(a: f64, leader: f64, x0: f64, k: f64, c: f64, t_end: f64) -> Vec<f64> {
    let (mut t, mut x) = (0.0, x0);
    let mut times = vec![0.0];
    loop {
        let e = x - leader;
        let u = a * x - k * e.abs().sqrt() * e.signum();
        let span = (u / a - x).abs();
        if c >= span {
            break;
        }
        let tau = -(1.0 - c / span).ln() / a;
        if t + tau > t_end {
            break;
        }
        t += tau;
        x = u / a + (x - u / a) * (-a * tau).exp();
        times.push(t);
    }
    times
}

#[test]
fn closed_form_event_times_within_1e9() {
    let (a, leader, x0, k, c, t_end) = (1.5, 0.5, 3.0, 2.0, 0.05, 4.0);
    let want = closed_form_times(a, leader, x0, k, c, t_end);
    assert!(want.len() > 20, "{} events", want.len());
    for method in [Method::Dopri5, Method::Rk4] {
        let dt = if method == Method::Rk4 { 1e-3 } else { 1e-2 };
        let p = Located {
            method,
            ..tight(dt)
        };
        let sc = located(scalar(a, leader, x0, k, static_gap(c), dt, t_end, None), p);
        let ev = events(&sc);
        assert_eq!(ev.t.len(), want.len(), "{method:?}");
        let worst =
            ev.t.iter()
                .zip(&want)
                .map(|(g, w)| (g - w).abs())
                .fold(0.0, f64::max);
        // RK4 at dt = 1e-3 has a local error of dt^5 per step (~1e-15), its Hermite
        // interpolant dt^4 (1e-12): both well inside 1e-9.
        assert!(worst < 1e-9, "{method:?}: worst event time error {worst:e}");
        assert!(ev.reason[1..].iter().all(|r| *r == Reason::Trigger.code()));
    }
}

#[test]
fn the_recording_grid_does_not_move_the_events() {
    let (a, leader, x0, k, c, t_end) = (1.5, 0.5, 3.0, 2.0, 0.05, 4.0);
    let run_dt = |dt: f64| {
        let p = Located {
            zeno_dwell: 1e-3,
            ..tight(dt)
        };
        events(&located(
            scalar(a, leader, x0, k, static_gap(c), dt, t_end, None),
            p,
        ))
    };
    let (coarse, fine) = (run_dt(1e-2), run_dt(1e-3));
    assert_eq!(coarse.t.len(), fine.t.len());
    for (x, y) in coarse.t.iter().zip(&fine.t) {
        assert!((x - y).abs() < 1e-9, "{x} against {y}");
    }
}

/// A pulse of the disturbance lifts the follower by ~0.71 within ~0.03 s, inside one
/// grid interval [0.5, 0.6] of dt = 0.1.
fn pulse() -> Option<ForcingFn> {
    Some(Box::new(|t, out| {
        out[0] = 40.0 * (-((t - 0.55) / 0.01).powi(2)).exp();
    }))
}

#[test]
fn two_crossings_inside_one_grid_step_are_both_found() {
    let trig = static_gap(0.3);
    let mk = || scalar(0.0, 0.0, 0.0, 0.1, trig, 0.1, 1.0, pulse());
    let loc = events(&located(mk(), Located::defaults(0.1)));
    let inside: Vec<f64> = loc
        .t
        .iter()
        .copied()
        .filter(|t| *t > 0.5 && *t < 0.6)
        .collect();
    assert_eq!(inside.len(), 2, "located events {:?}", loc.t);
    // The sampled run at the same dt sees the gap only at the grid: one event, at 0.6.
    let coarse = events(&mk());
    assert!(
        coarse.t.iter().all(|t| !(*t > 0.5 && *t < 0.6)),
        "{:?}",
        coarse.t
    );
    // The reference: the sampled semantics on a grid 10^4 times finer.
    let fine = events(&scalar(0.0, 0.0, 0.0, 0.1, trig, 1e-5, 1.0, pulse()));
    assert_eq!(fine.t.len(), loc.t.len(), "fine {:?}", fine.t);
    for (x, y) in loc.t.iter().zip(&fine.t) {
        assert!(
            *y - x >= -1e-12 && *y - x < 2e-5,
            "located {x} against fine {y}"
        );
    }
}

#[test]
fn periodic_and_heartbeat_fire_exactly_on_time() {
    let h = 0.3;
    let sc = located(
        scalar(
            1.0,
            0.0,
            2.0,
            1.0,
            TriggerParams::periodic(h).unwrap(),
            0.1,
            3.0,
            None,
        ),
        Located::defaults(0.1),
    );
    let ev = events(&sc);
    assert_eq!(ev.t.len(), 11);
    for (k, t) in ev.t.iter().enumerate() {
        assert!((t - k as f64 * h).abs() < 1e-12, "event {k} at {t}");
    }
    // A rule that never fires on its own (threshold 100) and a heartbeat of 0.7.
    let beat = static_gap(100.0).with_max_interval(0.7).unwrap();
    let ev = events(&located(
        scalar(1.0, 0.0, 2.0, 1.0, beat, 0.1, 3.0, None),
        Located::defaults(0.1),
    ));
    assert_eq!(ev.t.len(), 5);
    for (k, t) in ev.t.iter().enumerate().skip(1) {
        assert!((t - k as f64 * 0.7).abs() < 1e-12, "heartbeat {k} at {t}");
        assert_eq!(ev.reason[k], Reason::Heartbeat.code());
    }
}

#[test]
fn dwell_time_fires_at_its_end_when_the_rule_holds_there() {
    // The gap reaches 0.05 after about 0.017 s (closed form above); a dwell of 0.25
    // holds every event back to exactly t_last + 0.25 while the gap stays above c.
    let trig = static_gap(0.05).with_min_interval(0.25).unwrap();
    let ev = events(&located(
        scalar(1.5, 0.5, 3.0, 2.0, trig, 0.01, 1.0, None),
        Located::defaults(0.01),
    ));
    assert!(ev.t.len() >= 4);
    for k in 1..4 {
        assert!(
            (ev.t[k] - 0.25 * k as f64).abs() < 1e-12,
            "event {k} at {}",
            ev.t[k]
        );
        assert!(ev.iet[k] >= 0.25 - 1e-12);
    }
}

#[test]
fn a_level_rule_above_its_threshold_is_zeno_at_once() {
    let level = TriggerParams::static_threshold(0.1).unwrap();
    let mk = |on_zeno| {
        let p = Located {
            on_zeno,
            zeno_dwell: 0.05,
            ..Located::defaults(0.01)
        };
        located(scalar(1.0, 0.0, 2.0, 1.0, level, 0.01, 2.0, None), p)
    };
    let fail = run(&mk(OnZeno::Error)).unwrap_err();
    assert_eq!(
        fail.error,
        SimError::Zeno {
            agent: 1,
            t: 0.0,
            t_zeno: 0.0
        }
    );
    assert!(fail.error.to_string().contains("on_zeno = \"regularize\""));
    assert!(fail.error.to_string().contains("min_interval"));
    let stopped = run(&mk(OnZeno::Stop)).unwrap();
    assert_eq!(stopped.zeno.map(|z| (z.agent, z.t)), Some((1, 0.0)));
    let reg = run(&mk(OnZeno::Regularize)).unwrap();
    assert!(reg.zeno.is_none());
    let ev = reg.events.unwrap();
    // Fires every zeno_dwell while |e| >= 0.1, the first of them with reason zeno.
    assert_eq!(ev.reason[1], Reason::Zeno.code());
    assert!((ev.t[1] - 0.05).abs() < 1e-12);
    assert!(
        ev.iet[1..].iter().all(|h| *h >= 0.05 - 1e-12),
        "{:?}",
        ev.iet
    );
    assert!(ev.reason[2..].iter().all(|r| *r == Reason::Trigger.code()));
}

#[test]
fn repeated_runs_and_thread_counts_give_identical_events() {
    let sc = located(
        scalar(1.5, 0.5, 3.0, 2.0, static_gap(0.05), 0.01, 4.0, pulse()),
        Located::defaults(0.01),
    );
    // Debug text: NaN (the leader's e, sigma, u) prints alike, and `{:?}` of a float
    // is its shortest round-trip form, so equal text is equal bits.
    let first = format!("{:?}", run(&sc).unwrap());
    for threads in [Some(1), Some(4), None] {
        let again = run_with(&sc, threads, &AtomicBool::new(false)).unwrap();
        assert!(format!("{again:?}") == first, "threads {threads:?}");
    }
}

#[test]
fn located_options_are_checked() {
    let base = || scalar(1.0, 0.0, 2.0, 1.0, static_gap(0.1), 0.01, 1.0, None);
    let bad = |p: Located| {
        base()
            .with_events(Events::Located(p))
            .err()
            .unwrap()
            .to_string()
    };
    let d = Located::defaults(0.01);
    assert!(
        bad(Located { rtol: -1.0, ..d })
            .starts_with("simulation.rtol: must be finite and > 0, got -1")
    );
    assert!(
        bad(Located {
            event_tol: 0.0,
            ..d
        })
        .starts_with("simulation.event_tol")
    );
    assert!(bad(Located { zeno_count: 1, ..d }).starts_with("simulation.zeno_count: must be >= 2"));
    assert!(
        bad(Located {
            zeno_dwell: f64::NAN,
            ..d
        })
        .starts_with("simulation.zeno_dwell")
    );
}

#[test]
fn inter_event_times_below_zeno_tol_make_a_follower_zeno() {
    // A gap of 1e-6 at a rate |x'| of about 2: events about 5e-7 s apart, below
    // zeno_tol = 1e-3, so the fifth short one in a row is a Zeno finding (way (b)); the
    // times are about equal (ratio about 1), so t_zeno = t.
    let p = Located {
        zeno_count: 5,
        zeno_tol: 1e-3,
        ..Located::defaults(0.01)
    };
    let sc = located(
        scalar(1.5, 0.5, 3.0, 2.0, static_gap(1e-6), 0.01, 1.0, None),
        p,
    );
    let fail = run(&sc).unwrap_err();
    let SimError::Zeno { agent, t, t_zeno } = fail.error else {
        panic!("{:?}", fail.error);
    };
    let ev = fail.partial.events.unwrap();
    assert_eq!(agent, 1);
    assert_eq!(ev.t.len(), 6, "init and five short intervals");
    assert_eq!(t, ev.t[5]);
    assert!(t > 0.0 && t < 5e-6, "{t}");
    // The last two intervals give r = h5 / h4; t_zeno follows the geometric series.
    let (h4, h5) = (ev.iet[4], ev.iet[5]);
    let r = h5 / h4;
    let want = if r < 1.0 { t + h5 * r / (1.0 - r) } else { t };
    assert_eq!(t_zeno, want);
}

#[test]
fn identical_followers_fire_together_once_per_instant() {
    // Two copies of the scalar follower: every crossing is the same instant for both;
    // each fires once there (no event is repeated, no instant loops).
    let graph = Graph::from_edges(2, &[], &[1.0, 1.0]).unwrap();
    let drift = || -> FieldFn { Box::new(|_, x, out| out[0] = -1.5 * x[0]) };
    let drifts: Vec<FieldFn> = vec![Box::new(|_, _, out| out.fill(0.0)), drift(), drift()];
    let sc = Scenario::new(ScenarioSpec {
        k: 2.0,
        triggers: vec![static_gap(0.05); 2].into(),
        ..common::spec_1d(
            graph,
            vec![0.5, 3.0, 3.0],
            drifts,
            vec![None, None, None],
            0.01,
            4.0,
        )
    })
    .unwrap();
    let ev = events(&located(sc, tight(0.01)));
    let want = closed_form_times(1.5, 0.5, 3.0, 2.0, 0.05, 4.0);
    assert_eq!(ev.t.len(), 2 * want.len());
    for (q, pair) in ev.t.chunks(2).enumerate() {
        assert_eq!(pair[0], pair[1], "instant {q}");
        assert_eq!(&ev.agent[2 * q..2 * q + 2], &[1, 2]);
        assert!((pair[0] - want[q]).abs() < 1e-9);
    }
}
