//! The paper's example from expressions (as `etsmc.simulate` runs it: law `paper`, full
//! recording) for `T` seconds at `dt = 1e-4`, for counting instructions per step:
//! `valgrind --tool=callgrind target/release/examples/paper_steps 0.2` and `... 0.4`,
//! the difference over 2,000 steps (benchmarks/README.md, the paper example).
//! `cargo build --release -p etsmc-core --features sim --example paper_steps`
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let t_end: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |a| a.parse().expect("T in seconds"));
    let sc = common::paper_desc("paper", "0", [0.0; 4], t_end, 1e-4)
        .build()
        .expect("the paper's example is valid");
    let out = etsmc_core::sim::run(&sc).expect("the paper's example runs");
    let x = &out.trajectory.as_ref().expect("recorded").x[0];
    println!(
        "steps {} events {} x_end {:?}",
        out.steps,
        out.events.as_ref().expect("logged").len(),
        &x[x.len() - 5..]
    );
}
