//! A sweep batch of the paper's example from expressions (as `benchmarks/run.py --only
//! sweep` runs it: law `paper`, summary only, dt = 1e-3, K spread over [5, 30]) on one
//! thread, for counting instructions per run and step:
//! `valgrind --tool=callgrind target/release/examples/sweep_steps 1` and `... 2`, the
//! difference over 32 runs of 1,000 steps (benchmarks/README.md, sweeps as lanes).
//! `cargo build --release -p etsmc-core --features sim --example sweep_steps`
#[path = "../tests/common/mod.rs"]
mod common;

use std::sync::atomic::AtomicBool;

/// Runs in the sweep: two windows of 16.
const RUNS: usize = 32;

fn main() {
    let t_end: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |a| a.parse().expect("T in seconds"));
    let descs: Vec<_> = (0..RUNS)
        .map(|j| {
            let mut d = common::paper_desc("paper", "0", [0.0; 4], t_end, 1e-3);
            d.k = 5.0 + 25.0 * j as f64 / (RUNS - 1) as f64;
            d.recording.trajectory = false;
            d.recording.events = false;
            d
        })
        .collect();
    let outs = etsmc_core::sim::sweep(&descs, Some(1), &AtomicBool::new(false));
    let (mut events, mut err) = (0u64, 0.0);
    for out in outs {
        let s = out
            .expect("not stopped")
            .expect("the paper's example runs")
            .summary;
        events += s.events.iter().sum::<u64>();
        err += s.final_error.iter().sum::<f64>();
    }
    println!("runs {RUNS} events {events} sum of final errors {err:?}");
}
