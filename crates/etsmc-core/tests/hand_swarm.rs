//! The harness's `local` law against an independent implementation: the hand-written
//! swarm of `examples/swarm_hardcoded.rs` (the benchmarks' practical limit (d): plain
//! loops, no expressions, no shared code with the harness) on the paper's leader and
//! four dynamics over a random graph. Both do the same arithmetic in the same order, so
//! every final state and every follower's event count must be equal to the last bit, on
//! one thread and on two.
#![cfg(feature = "sim")]

mod common;

#[path = "../examples/swarm_hardcoded.rs"]
#[allow(dead_code)]
mod hand;

use etsmc_core::sim::{FollowerKind, FollowerTable, Recording, ScenarioDesc, preset, run_with};
use std::sync::atomic::AtomicBool;

const N: usize = 3000; // three chunks: the parallel path runs with two threads
const STEPS: usize = 300;
const DT: f64 = 1e-3;

/// A random digraph in which every follower hears the leader through a chain: follower
/// i > 1 hears an earlier one, every 50th is pinned, plus N random extra edges; edges
/// sorted by (i, j), as the harness sums them.
fn graph() -> (Vec<(u32, u32, f64)>, Vec<f64>) {
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut edges = Vec::new();
    let mut pinning = vec![0.0; N];
    for i in 1..=N {
        if i % 50 == 1 {
            pinning[i - 1] = 1.0;
        } else {
            edges.push((i as u32, (1 + next() as usize % (i - 1)) as u32, 1.0));
        }
    }
    for _ in 0..N {
        let (i, j) = (1 + next() as usize % N, 1 + next() as usize % N);
        if i != j {
            edges.push((i as u32, j as u32, 0.5 + (next() % 4) as f64 * 0.25));
        }
    }
    edges.sort_by_key(|&(i, j, _)| (i, j));
    edges.dedup_by_key(|&mut (i, j, _)| (i, j));
    (edges, pinning)
}

fn x0() -> Vec<f64> {
    (0..N)
        .map(|i| ((i * 7919) % 2001) as f64 / 100.0 - 10.0)
        .collect()
}

fn scenario(edges: &[(u32, u32, f64)], pinning: Vec<f64>) -> ScenarioDesc {
    let (definitions, leader) = common::paper_leader();
    let kinds = common::PAPER_DYNAMICS
        .iter()
        .map(|d| FollowerKind {
            dynamics: vec![d.to_string()],
            disturbance: vec!["0".into()],
            trigger: None,
        })
        .collect();
    ScenarioDesc {
        m: 1,
        t_end: STEPS as f64 * DT,
        dt: DT,
        // The states at t = 0 and at the end.
        recording: Recording {
            every: STEPS,
            trajectory: true,
            events: false,
        },
        settle_tol: 1e-2,
        events: Default::default(),
        definitions,
        leader,
        followers: vec![],
        follower_table: Some(FollowerTable {
            kinds,
            kind: (0..N).map(|i| (i % 4) as u32).collect(),
            x0: x0(),
            offset: vec![0.0; N],
        }),
        adjacency: None,
        edges: Some(
            edges
                .iter()
                .map(|&(i, j, a)| (i as usize, j as usize, a))
                .collect(),
        ),
        pinning,
        law: "local".into(),
        k: preset::constants::K,
        tau: preset::constants::TAU,
        trigger: preset::trigger_desc("sigma", Some("gap")),
    }
}

#[test]
fn the_harness_equals_the_hand_written_swarm_to_the_last_bit() {
    let (edges, pinning) = graph();
    let sc = scenario(&edges, pinning.clone()).build().unwrap();
    let hand = hand::HandSwarm::new(&edges, pinning, x0()).run(STEPS, DT, 1);
    assert!(
        hand.events.iter().sum::<u64>() > 10 * N as u64,
        "the triggers fire often"
    );
    for threads in [1, 2] {
        let out = run_with(&sc, Some(threads), &AtomicBool::new(false)).unwrap();
        let x = &out.trajectory.as_ref().unwrap().x[0];
        assert_eq!(x.len(), 2 * (N + 1), "rows at t = 0 and t = T");
        let end = &x[N + 1..];
        assert_eq!(end[0].to_bits(), hand.x_leader.to_bits(), "leader");
        for i in 0..N {
            assert_eq!(
                end[i + 1].to_bits(),
                hand.x[i].to_bits(),
                "follower {}: {} against {}",
                i + 1,
                end[i + 1],
                hand.x[i]
            );
        }
        // The held controls: a last-bit change in one is too small to show in the
        // states' rounding, but not here.
        let u = &out.trajectory.as_ref().unwrap().u[0][N + 2..];
        assert_eq!(u.len(), N);
        let differ = (0..N)
            .filter(|&i| u[i].to_bits() != hand.u[i].to_bits())
            .count();
        assert_eq!(differ, 0, "followers with another held control");
        assert_eq!(out.summary.events, hand.events, "events per follower");
    }
    // Two threads in the hand-written swarm give the same numbers too.
    let two = hand::HandSwarm::new(&graph().0, graph().1, x0()).run(STEPS, DT, 2);
    assert_eq!(two.x, hand.x);
}
