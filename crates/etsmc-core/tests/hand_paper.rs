//! The harness's `paper` law against an independent implementation: the hand-written
//! example of `examples/paper_hardcoded.rs` (the benchmarks' practical limit (c): the
//! drifts as Rust code, `H^-1` solved by hand from the graph's triangular structure,
//! no expressions, no shared code with the harness). The paper's example from the
//! scenario text must end in the same state, to the last bit, with the same events.
#![cfg(feature = "sim")]

mod common;

#[path = "../examples/paper_hardcoded.rs"]
#[allow(dead_code)]
mod hand;

use etsmc_core::sim::run;

#[test]
fn the_harness_equals_the_hand_written_paper_example_to_the_last_bit() {
    let (t_end, dt) = (2.0, 1e-4);
    let out = run(&common::paper_desc("paper", "0", [0.0; 4], t_end, dt)
        .build()
        .unwrap())
    .unwrap();
    let hand = hand::run(t_end, dt);
    let x = &out.trajectory.as_ref().unwrap().x[0];
    let end = &x[x.len() - 5..];
    for (a, (mine, theirs)) in end.iter().zip(&hand.x).enumerate() {
        assert_eq!(
            mine.to_bits(),
            theirs.to_bits(),
            "agent {a}: {mine} against {theirs}"
        );
    }
    // The held controls: a last-bit change in a control is too small to show in the
    // states' rounding, but not here.
    let u = &out.trajectory.as_ref().unwrap().u[0];
    for (i, (mine, theirs)) in u[u.len() - 4..].iter().zip(&hand.u).enumerate() {
        assert_eq!(mine.to_bits(), theirs.to_bits(), "u of follower {}", i + 1);
    }
    assert_eq!(out.events.as_ref().unwrap().len(), hand.events);
    assert!(
        hand.events > 20_000,
        "the triggers fire often: {}",
        hand.events
    );
}
