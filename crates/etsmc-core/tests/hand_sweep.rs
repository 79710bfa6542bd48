//! The harness's sweep (runs batched as lanes, the `paper` law) against an independent
//! implementation: the hand-written sweep of `examples/sweep_hardcoded.rs` (the
//! benchmarks' practical limit (h): the drifts as Rust code over blocks of runs, `H`
//! factorized once with nalgebra, no expressions, no shared code with the harness). Every
//! run of a gain sweep must end in the same states, to the last bit, with the same events
//! per follower, whatever the threads and the hand-written block's width.
#![cfg(feature = "sim")]

mod common;

#[path = "../examples/sweep_hardcoded.rs"]
#[allow(dead_code)]
mod hand;

use std::sync::atomic::AtomicBool;

use etsmc_core::sim::{ScenarioDesc, sweep};

/// Runs: one block of 16 and a part of one (the spare lanes of the last block).
const RUNS: usize = 24;
const T_END: f64 = 1.5;
const DT: f64 = 1e-3;

fn gains() -> Vec<f64> {
    (0..RUNS)
        .map(|j| 5.0 + 25.0 * j as f64 / (RUNS - 1) as f64)
        .collect()
}

fn descs(trajectory: bool) -> Vec<ScenarioDesc> {
    gains()
        .into_iter()
        .map(|k| {
            let mut d = common::paper_desc("paper", "0", [0.0; 4], T_END, DT);
            d.k = k;
            d.recording.trajectory = trajectory;
            d.recording.events = false;
            d
        })
        .collect()
}

#[test]
fn the_sweep_equals_the_hand_written_sweep_to_the_last_bit() {
    let steps = (T_END / DT).round() as usize;
    let stop = AtomicBool::new(false);
    for threads in [1, 2] {
        // The final states from the trajectories; the summary-only sweep of the benchmark
        // for the events and the final errors.
        let full = sweep(&descs(true), Some(threads), &stop);
        let summary = sweep(&descs(false), Some(threads), &stop);
        for lanes in [4, 8, 16] {
            let hand = hand::sweep_lanes(&gains(), steps, DT, threads, lanes);
            assert_eq!(hand.len(), RUNS);
            for (j, ((full, summary), hand)) in full.iter().zip(&summary).zip(&hand).enumerate() {
                let full = full.as_ref().unwrap().as_ref().unwrap();
                let summary = &summary.as_ref().unwrap().as_ref().unwrap().summary;
                let x = &full.trajectory.as_ref().unwrap().x[0];
                let end = &x[x.len() - 5..];
                for (a, (mine, theirs)) in end.iter().zip(&hand.x).enumerate() {
                    assert_eq!(
                        mine.to_bits(),
                        theirs.to_bits(),
                        "run {j}, agent {a}, threads {threads}, lanes {lanes}: {mine} against {theirs}"
                    );
                }
                assert_eq!(
                    summary.events, hand.events,
                    "run {j}, threads {threads}, lanes {lanes}"
                );
                assert_eq!(full.summary.events, hand.events, "run {j}");
                for i in 0..4 {
                    let e = (hand.x[i + 1] - hand.x[0]).abs();
                    assert_eq!(
                        summary.final_error[i].to_bits(),
                        e.to_bits(),
                        "run {j}, follower {}",
                        i + 1
                    );
                }
            }
        }
    }
}

#[test]
fn the_gains_change_the_runs_and_the_triggers_fire_often() {
    // Not a sweep of one run: the ends differ run by run, and the runs fire more than the
    // initial sample.
    let steps = (T_END / DT).round() as usize;
    let hand = hand::sweep_lanes(&gains(), steps, DT, 1, 16);
    for pair in hand.windows(2) {
        assert_ne!(pair[0].x[1..], pair[1].x[1..]);
    }
    assert!(hand.iter().all(|r| r.events.iter().all(|&e| e > 100)));
}
