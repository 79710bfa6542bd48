//! Parallel runs and sweeps give the same numbers as sequential ones.
#![cfg(feature = "sim")]
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use etsmc_core::sim::preset::{Case, sinha2017};
use etsmc_core::sim::{
    CHUNK, EventLog, FieldFn, FnModel, ForcingFn, Graph, Law, PARALLEL_MIN, Recording, Scenario,
    ScenarioSpec, SimError, SimOutput, run, run_with,
};
use etsmc_core::{SignalKind, SignalMode, TriggerParams};

/// A random tree rooted at the leader plus extra edges (a fixed LCG, no dependency).
fn swarm(n: usize, m: usize) -> Scenario {
    swarm_with(n, m, |_| None)
}

/// [`swarm`] with the trigger `other(i)` for follower `i` where it gives one.
fn swarm_with(n: usize, m: usize, other: impl Fn(usize) -> Option<TriggerParams<f64>>) -> Scenario {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move |k: usize| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as usize) % k.max(1)
    };
    let mut edges = Vec::new();
    let mut pin = vec![0.0; n];
    pin[0] = 1.0;
    for i in 1..n {
        let parent = next(i); // an earlier follower: every follower is reachable
        edges.push((i + 1, parent + 1, 1.0));
        if i % 3 == 0 {
            let other = next(n);
            if other != i && other != parent {
                edges.push((i + 1, other + 1, 0.5));
            }
        }
        if i % 97 == 0 {
            pin[i] = 1.0;
        }
    }
    let graph = Graph::from_edges(n, &edges, &pin).unwrap();
    let mut drifts: Vec<FieldFn> = vec![Box::new(|t: f64, x: &[f64], out: &mut [f64]| {
        for c in 0..out.len() {
            out[c] = t.cos() + 0.2 * x[c].sin();
        }
    })];
    let mut dist: Vec<Option<ForcingFn>> = vec![None];
    for i in 0..n {
        drifts.push(Box::new(move |t: f64, x: &[f64], out: &mut [f64]| {
            for c in 0..out.len() {
                out[c] = match i % 4 {
                    0 => 0.1 * x[c].sin().cbrt() + (2.0 * t).cos(),
                    1 => 0.1 * x[c].sin(),
                    2 => -x[c] * t.cos() - x[c].sin(),
                    _ => x[c].sin() + (-x[c] * t).exp().cos(),
                };
            }
        }));
        dist.push((i % 5 == 0).then(|| {
            Box::new(|t: f64, out: &mut [f64]| out.fill(0.3 * (9.8696 * t * t).sin())) as ForcingFn
        }));
    }
    let x0: Vec<f64> = (0..(n + 1) * m)
        .map(|q| ((q * 7919) % 200) as f64 / 10.0 - 10.0)
        .collect();
    let trigger = TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap();
    Scenario::new(ScenarioSpec {
        m,
        t_end: 0.05,
        dt: 1e-3,
        recording: Recording::default(),
        settle_tol: 1e-2,
        graph,
        law: Law::Local,
        k: 3.0,
        tau: 0.5,
        triggers: (0..n)
            .map(|i| other(i).unwrap_or(trigger))
            .collect::<Vec<_>>()
            .into(),
        x0,
        offsets: vec![0.0; n * m],
        model: Arc::new(FnModel::new(drifts, dist)),
    })
    .unwrap()
}

#[test]
fn parallel_swarm_is_bit_identical_to_sequential() {
    for m in [1, 2] {
        let sc = swarm(PARALLEL_MIN + 1500, m);
        let stop = AtomicBool::new(false);
        let seq = run(&sc).unwrap();
        let two = run_with(&sc, Some(2), &stop).unwrap();
        let all = run_with(&sc, None, &stop).unwrap();
        assert!(seq.events.as_ref().unwrap().len() > sc.followers());
        // PartialEq on f64 columns: NaN != NaN, so compare bit patterns.
        let bits = |o: &etsmc_core::sim::SimOutput| {
            let tr = o.trajectory.as_ref().unwrap();
            let ev = o.events.as_ref().unwrap();
            let mut v: Vec<u64> = tr.x.iter().flatten().map(|x| x.to_bits()).collect();
            v.extend(tr.u.iter().flatten().map(|x| x.to_bits()));
            v.extend(tr.sigma.iter().flatten().map(|x| x.to_bits()));
            v.extend(ev.t.iter().map(|x| x.to_bits()));
            v.extend(ev.agent.iter().map(|&a| a as u64));
            v.extend(ev.u.iter().flatten().map(|x| x.to_bits()));
            v.extend(o.summary.rms_error.iter().map(|x| x.to_bits()));
            v
        };
        assert_eq!(bits(&seq), bits(&two), "m = {m}: 1 vs 2 threads");
        assert_eq!(bits(&seq), bits(&all), "m = {m}: 1 vs all threads");
    }
}

/// Every column of the event log and of the summary, as bit patterns (`PartialEq` on
/// f64 has NaN != NaN).
fn event_bits(o: &SimOutput) -> Vec<u64> {
    let ev = o.events.as_ref().unwrap();
    let f = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut v: Vec<u64> = ev.agent.iter().map(|&a| a as u64).collect();
    v.extend(&ev.k);
    v.extend(&ev.step);
    v.extend(f(&ev.t));
    v.extend(f(&ev.iet));
    v.extend(&ev.iet_steps);
    v.extend(ev.reason.iter().map(|&r| r as u64));
    v.extend(f(&ev.s));
    v.extend(f(&ev.g));
    ev.u.iter().for_each(|c| v.extend(f(c)));
    let s = &o.summary;
    v.extend(&s.events);
    for col in [
        &s.iet_min,
        &s.iet_median,
        &s.iet_max,
        &s.rms_error,
        &s.control_effort,
    ] {
        v.extend(f(col));
    }
    v
}

/// The median of each follower's inter-event times, computed apart from the harness:
/// every row of the log visited once, each follower's times sorted.
fn medians_of(ev: &EventLog, n: usize) -> Vec<f64> {
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); n];
    for q in 0..ev.len() {
        if ev.k[q] > 0 {
            per[ev.agent[q] as usize - 1].push(ev.iet[q]);
        }
    }
    per.into_iter()
        .map(|mut v| {
            v.sort_by(f64::total_cmp);
            match v.len() {
                0 => f64::NAN,
                l if l % 2 == 1 => v[l / 2],
                l => 0.5 * (v[l / 2 - 1] + v[l / 2]),
            }
        })
        .collect()
}

#[test]
fn parallel_event_log_is_merged_in_step_and_agent_order() {
    // Six chunks of followers, on more threads than chunks too: a log merged in the order
    // the chunks finish (or without the last tick's buffers) would differ from the
    // sequential run's, which writes its rows straight into the log.
    let n = 5 * CHUNK + 300;
    // The followers of every other chunk sample every 10th step only: at the other
    // ticks their chunks log nothing.
    let periodic = TriggerParams::periodic(1e-2)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Level)
        .unwrap();
    let sc = swarm_with(n, 1, |i| (i / CHUNK % 2 == 1).then_some(periodic));
    let stop = AtomicBool::new(false);
    let seq = run(&sc).unwrap();
    let ev = seq.events.as_ref().unwrap();
    assert!(ev.len() > 2 * n, "too few events: {}", ev.len());
    // Each tick's events are in agent order and the ticks in order.
    for q in 1..ev.len() {
        assert!(
            (ev.step[q - 1], ev.agent[q - 1]) < (ev.step[q], ev.agent[q]),
            "row {q} out of order"
        );
    }
    // Chunks 1 and 3 log nothing at step 5, chunk 0 does.
    let logged = |s: u64, c: u32| {
        (0..ev.len()).any(|q| ev.step[q] == s && (ev.agent[q] - 1) / CHUNK as u32 == c)
    };
    assert!(logged(5, 0) && !logged(5, 1) && !logged(5, 3) && logged(10, 1));
    // Every event of the statistics is in the log, k counting up per follower.
    let total: u64 = seq.summary.events.iter().sum();
    assert_eq!(total as usize, ev.len());
    let mut next_k = vec![0u64; n];
    for q in 0..ev.len() {
        let i = ev.agent[q] as usize - 1;
        assert_eq!(ev.k[q], next_k[i], "row {q}");
        next_k[i] += 1;
    }
    let expected = medians_of(ev, n);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&seq.summary.iet_median), bits(&expected));
    for threads in [2, 3, 8] {
        let par = run_with(&sc, Some(threads), &stop).unwrap();
        assert_eq!(event_bits(&seq), event_bits(&par), "{threads} threads");
    }
}

#[test]
fn a_stopped_parallel_run_keeps_its_last_tick_of_events() {
    // Stopped before its first step: the initial samples, logged by the parallel tick at
    // t = 0 into the chunk buffers, are in the partial log.
    let n = PARALLEL_MIN + 10;
    let sc = swarm(n, 1);
    let fail = run_with(&sc, Some(2), &AtomicBool::new(true)).unwrap_err();
    assert!(matches!(fail.error, SimError::Interrupted { t } if t == 0.0));
    let ev = fail.partial.events.as_ref().unwrap();
    assert_eq!(ev.agent, (1..=n as u32).collect::<Vec<_>>());
    assert!(ev.k.iter().all(|&k| k == 0));
}

#[test]
fn stop_flag_interrupts_with_a_partial_result() {
    let sc = swarm(100, 1);
    let stop = AtomicBool::new(true);
    let fail = run_with(&sc, Some(1), &stop).unwrap_err();
    assert!(matches!(fail.error, SimError::Interrupted { t } if t == 0.0));
    assert_eq!(fail.partial.events.as_ref().unwrap().len(), 100); // the init events
}

#[test]
fn sweep_matches_single_runs_and_keeps_failures() {
    use etsmc_core::sim::{AgentDesc, ScenarioDesc, TriggerDesc, sweep};
    let base = |k: f64, dt: f64| ScenarioDesc {
        m: 1,
        t_end: 0.5,
        dt,
        recording: Recording {
            every: 1,
            trajectory: false,
            events: false,
        },
        settle_tol: 1e-2,
        events: Default::default(),
        definitions: vec![],
        leader: AgentDesc {
            dynamics: vec!["cos(t)".into()],
            x0: vec![0.0],
            offset: vec![0.0],
            disturbance: vec!["0".into()],
            trigger: None,
        },
        followers: (0..3)
            .map(|i| AgentDesc {
                dynamics: vec!["0.1*sin(x)".into()],
                x0: vec![i as f64 + 1.0],
                offset: vec![0.0],
                disturbance: vec!["0".into()],
                trigger: None,
            })
            .collect(),
        follower_table: None,
        adjacency: None,
        edges: Some(vec![(2, 1, 1.0), (3, 2, 1.0)]),
        pinning: vec![1.0, 0.0, 0.0],
        law: "cancel".into(),
        k,
        tau: 0.5,
        trigger: TriggerDesc {
            rule: "static".into(),
            params: vec![("c0".into(), 0.01)],
            signal: "tracking".into(),
            mode: Some("gap".into()),
            min_interval: 0.0,
            max_interval: f64::INFINITY,
            own: None,
        },
    };
    let descs: Vec<ScenarioDesc> = vec![
        base(1.0, 1e-3),
        base(-1.0, 1e-3), // invalid K: that run fails, the others stay
        base(5.0, 1e-3),
        base(2.0, 1.0), // dt > t_end
        base(9.0, 1e-3),
    ];
    let stop = AtomicBool::new(false);
    let one = sweep(&descs, Some(1), &stop);
    let two = sweep(&descs, Some(2), &stop);
    assert_eq!(one.len(), 5);
    for (q, (a, b)) in one.iter().zip(&two).enumerate() {
        match (a, b) {
            (Some(Ok(a)), Some(Ok(b))) => {
                assert_eq!(a.summary.rms_error, b.summary.rms_error);
                let single = run(&descs[q].build().unwrap()).unwrap();
                assert_eq!(a.summary.rms_error, single.summary.rms_error);
                assert_eq!(a.summary.events, single.summary.events);
            }
            (Some(Err(a)), Some(Err(b))) => assert_eq!(a, b),
            _ => panic!("run {q} differs between 1 and 2 threads"),
        }
    }
    assert_eq!(
        one[1]
            .as_ref()
            .unwrap()
            .as_ref()
            .unwrap_err()
            .field()
            .as_deref(),
        Some("controller.K")
    );
    assert_eq!(
        one[3]
            .as_ref()
            .unwrap()
            .as_ref()
            .unwrap_err()
            .field()
            .as_deref(),
        Some("simulation.dt")
    );
    let stopped = sweep(&descs, Some(2), &AtomicBool::new(true));
    assert!(stopped.iter().all(|r| r.is_none()));
}

#[test]
fn paper_preset_unchanged_by_threads_option() {
    let sc = Scenario::new(sinha2017(Case::Matched)).unwrap();
    let a = run(&sc).unwrap();
    let b = run_with(&sc, None, &AtomicBool::new(false)).unwrap();
    assert_eq!(a.summary.events, b.summary.events);
    assert_eq!(a.trajectory.unwrap().x, b.trajectory.unwrap().x);
}
