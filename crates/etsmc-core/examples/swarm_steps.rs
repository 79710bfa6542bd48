//! The benchmarks' swarm from expressions (as `etsmc.simulate` runs
//! `generators.swarm(n, seed=0)`: the paper's leader and four dynamics as a follower
//! table, law `local`, the `sinha2017` trigger on the gap of the sliding variable,
//! `record = "summary"`) for counting instructions per agent-step:
//! `valgrind --tool=callgrind target/release/examples/swarm_steps DIR 20 1` and
//! `... DIR 40 1`, the difference over 20 N agent-steps (benchmarks/README.md, the
//! swarm's instructions per agent-step).
//!
//! `cargo build --release -p etsmc-core --features sim --example swarm_steps`;
//! `swarm_steps DIR STEPS THREADS` reads the graph, pinning and initial states from the
//! files `benchmarks/run.py`'s `write_swarm` writes into `DIR` (those of
//! `swarm_hardcoded`), runs `STEPS` steps of `dt = 1e-3` and prints the event total.
#[path = "../tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use etsmc_core::sim::{FollowerKind, FollowerTable, Recording, ScenarioDesc, preset, run_with};

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect()
}

fn u32s(bytes: &[u8]) -> Vec<usize> {
    bytes
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize)
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, dir, steps, threads] = &args[..] else {
        panic!("usage: swarm_steps DIR STEPS THREADS");
    };
    let dir = Path::new(dir);
    let steps: usize = steps.parse().expect("STEPS");
    let threads: usize = threads.parse().expect("THREADS");
    let (i, j, w) = (
        u32s(&read(dir, "i.u32")),
        u32s(&read(dir, "j.u32")),
        f64s(&read(dir, "w.f64")),
    );
    let pinning = f64s(&read(dir, "pinning.f64"));
    let x0 = f64s(&read(dir, "x0.f64"));
    let n = x0.len();
    let dt = 1e-3;
    let (definitions, leader) = common::paper_leader();
    let kinds = common::PAPER_DYNAMICS
        .iter()
        .map(|d| FollowerKind {
            dynamics: vec![d.to_string()],
            disturbance: vec!["0".into()],
            trigger: None,
        })
        .collect();
    let desc = ScenarioDesc {
        m: 1,
        t_end: steps as f64 * dt,
        dt,
        recording: Recording {
            every: 1,
            trajectory: false,
            events: false,
        },
        settle_tol: 1e-2,
        events: Default::default(),
        definitions,
        leader,
        followers: vec![],
        follower_table: Some(FollowerTable {
            kinds,
            kind: (0..n).map(|i| (i % 4) as u32).collect(),
            x0,
            offset: vec![0.0; n],
        }),
        adjacency: None,
        edges: Some((0..i.len()).map(|e| (i[e], j[e], w[e])).collect()),
        pinning,
        law: "local".into(),
        k: preset::constants::K,
        tau: preset::constants::TAU,
        trigger: preset::trigger_desc("sigma", Some("gap")),
    };
    let sc = desc.build().expect("the swarm is valid");
    let out = run_with(&sc, Some(threads), &AtomicBool::new(false)).expect("the swarm runs");
    let events: u64 = out.summary.events.iter().sum();
    let err: f64 = out.summary.final_error.iter().sum();
    println!(
        "steps {} events {events} sum final error {err:e}",
        out.steps
    );
}
