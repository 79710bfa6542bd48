//! Harness loops compiled for the CPU's widest vectors (README, Performance): a pass
//! written as plain loops over lanes runs inside [`wide`], which compiles it for AVX2
//! where the CPU has it and as written elsewhere.
//!
//! The bits do not depend on the choice: Rust never fuses a multiplication and an
//! addition by itself, so a loop compiled for AVX2 computes every value with the same
//! correctly rounded operations as the plain build, four lanes at a time instead of two
//! (the test below runs a swarm through both).

/// `f()`, compiled for AVX2 where this CPU has it (`f` must be `#[inline(always)]` for
/// its body to be compiled so; what it calls without inlining keeps its own build).
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(test)]
    if tests::PLAIN.get() {
        return f();
    }
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if let Some(avx2) = fearless_simd::Level::new().as_avx2() {
        use fearless_simd::Simd;
        return avx2.vectorize(f);
    }
    f()
}

#[cfg(test)]
pub(super) mod tests {
    use std::format;
    use std::string::ToString;
    use std::sync::atomic::AtomicBool;
    use std::vec;
    use std::vec::Vec;

    use crate::sim::{
        AgentDesc, FollowerKind, FollowerTable, Recording, ScenarioDesc, preset, run_with,
    };

    std::thread_local! {
        /// `true`: [`super::wide`] runs the plain build on this thread.
        pub(super) static PLAIN: core::cell::Cell<bool> = const { core::cell::Cell::new(false) };
    }

    /// A swarm of `n` followers of the paper's four dynamics (the third disturbed) on a
    /// graph of two in-neighbours each, every fifth follower pinned, law `local`, the
    /// sinha2017 trigger on `signal` (`sigma` on its gap, or the tracking error), with the
    /// trajectory and the event log.
    pub(crate) fn swarm(n: usize, signal: &str) -> ScenarioDesc {
        let dynamics = [
            "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
            "0.1*sin(x) + cos(2*pi*t)",
            "-x*cos(t) - sin(x) - cos(x)",
            "sin(x) + cos(exp(-x*t))",
        ];
        let kinds = dynamics
            .iter()
            .enumerate()
            .map(|(k, d)| FollowerKind {
                dynamics: vec![d.to_string()],
                disturbance: vec![if k == 2 { "0.3*sin(5*t)" } else { "0" }.to_string()],
                trigger: None,
            })
            .collect();
        let mut edges = Vec::new();
        for i in 1..=n {
            let mut from = [(7 * i + 3) % n + 1, (13 * i + 5) % n + 1];
            from.sort_unstable();
            for (q, &j) in from.iter().enumerate() {
                if j != i && (q == 0 || from[0] != from[1]) {
                    edges.push((i, j, 0.5 + (i % 3) as f64));
                }
            }
        }
        let pinned = |i: usize| i % 5 == 1 || signal == "tracking";
        ScenarioDesc {
            m: 1,
            t_end: 0.3,
            dt: 1e-3,
            recording: Recording {
                every: 1,
                trajectory: true,
                events: true,
            },
            settle_tol: 1e-2,
            events: Default::default(),
            definitions: vec![("u0".into(), "2*cos(0.1*pi*t)/(1 + exp(-t))".into())],
            leader: AgentDesc {
                dynamics: vec!["u0*cos(t) + 0.2*sin(x)".into()],
                x0: vec![0.0],
                offset: vec![0.0],
                disturbance: vec!["0".into()],
                trigger: None,
            },
            followers: vec![],
            follower_table: Some(FollowerTable {
                kinds,
                kind: (0..n).map(|i| (i % 4) as u32).collect(),
                x0: (0..n).map(|i| (i as f64 * 0.37).sin() * 5.0).collect(),
                offset: (0..n).map(|i| 0.1 * (i % 7) as f64).collect(),
            }),
            adjacency: None,
            edges: Some(edges),
            pinning: (1..=n).map(|i| if pinned(i) { 1.0 } else { 0.0 }).collect(),
            law: "local".into(),
            k: preset::constants::K,
            tau: preset::constants::TAU,
            trigger: preset::trigger_desc(signal, (signal == "sigma").then_some("gap")),
        }
    }

    /// The harness's loops give the same bits in their plain and AVX2 builds: a swarm's
    /// trajectory, event log and summary, on one thread (the calling one, where the
    /// switch is). On a CPU without AVX2 both runs take the plain build.
    #[test]
    fn plain_and_avx2_loops_give_the_same_bits() {
        for signal in ["sigma", "tracking"] {
            let sc = swarm(300, signal).build().expect("the swarm is valid");
            let stop = AtomicBool::new(false);
            let wide = run_with(&sc, Some(1), &stop).expect("the swarm runs");
            PLAIN.set(true);
            let plain = run_with(&sc, Some(1), &stop);
            PLAIN.set(false);
            let plain = plain.expect("the swarm runs");
            let events = wide.events.as_ref().map_or(0, |e| e.agent.len());
            assert!(
                events > 3000,
                "{signal}: too few events to compare: {events}"
            );
            // `{:?}` writes every f64 so that it reads back to the same bits.
            assert_eq!(format!("{wide:?}"), format!("{plain:?}"), "{signal}");
        }
    }
}
