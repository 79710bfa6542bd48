//! Runs every case of the paper's example and prints the per-follower summary.
//! `cargo run --release -p etsmc-core --features sim --example paper`
use etsmc_core::sim::preset::{Case, sinha2017};
use etsmc_core::sim::{Scenario, run};

fn main() {
    for case in Case::ALL {
        let sc = Scenario::new(sinha2017(case)).expect("preset is valid");
        for w in sc.report().warnings {
            println!("warning: {w}");
        }
        let t0 = std::time::Instant::now();
        let out = run(&sc).expect("preset runs");
        let s = &out.summary;
        println!(
            "case {:<22} {:.3}s  steps {}",
            case.name(),
            t0.elapsed().as_secs_f64(),
            out.steps
        );
        for i in 0..out.n {
            println!(
                "  follower {} events {:>6} per-step {:.4} iet min {:.1e} med {:.1e} max {:.3} settle {:.3} final {:.2e} rms {:.3} tail {:.2e} effort {:.2}",
                s.agent[i],
                s.events[i],
                s.events_per_step[i],
                s.iet_min[i],
                s.iet_median[i],
                s.iet_max[i],
                s.settling_time[i],
                s.final_error[i],
                s.rms_error[i],
                s.rms_error_tail[i],
                s.control_effort[i]
            );
        }
    }
}
