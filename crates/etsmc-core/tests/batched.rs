//! Agents of one kind are evaluated together (one program over many states); the numbers
//! must be those of agents evaluated one by one. Sources that differ only in whitespace
//! compile to the same code but to different expressions, so every agent becomes a kind of
//! its own and takes the one-state path: the two runs must agree to the last bit.
#![cfg(feature = "sim")]

mod common;

use etsmc_core::sim::preset::{
    self,
    constants::{K, TAU},
};
use etsmc_core::sim::{AgentDesc, Recording, ScenarioDesc, SimOutput, run};

const KINDS_M1: [&str; 4] = [
    "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
    "0.1*sin(x) + cos(2*pi*t)",
    "-x*cos(t) - sin(x) - cos(x)",
    "sin(x) + cos(exp(-x*t))",
];

const KINDS_M2: [[&str; 2]; 3] = [
    ["x[1]", "-sin(x[0]) - 0.2*x[1] + cos(t)"],
    [
        "-x[0] + x[1]*x[1]/(1 + x[0]^2)",
        "atan2(x[0], 2 + x[1]) - x[1]",
    ],
    ["max(x[0], -1) - x[1]", "min(x[1], 1)*exp(-t) - x[0]"],
];

/// `n` followers on a ring with chords, kinds assigned cyclically; `spread` pads follower
/// i's sources with i spaces.
fn swarm(n: usize, m: usize, spread: bool) -> ScenarioDesc {
    swarm_padded(n, m, |_| spread)
}

/// [`swarm`], padding the sources of the followers `i` with `padded(i)`.
fn swarm_padded(n: usize, m: usize, padded: impl Fn(usize) -> bool) -> ScenarioDesc {
    let pad = |src: &str, i: usize| {
        if padded(i) {
            format!("{src}{}", " ".repeat(i))
        } else {
            src.to_string()
        }
    };
    let followers = (0..n)
        .map(|i| {
            let dynamics = if m == 1 {
                vec![pad(KINDS_M1[i % 4], i)]
            } else {
                KINDS_M2[i % 3].iter().map(|s| pad(s, i)).collect()
            };
            AgentDesc {
                dynamics,
                x0: (0..m)
                    .map(|c| ((i * 7 + c * 3) % 19) as f64 - 9.0)
                    .collect(),
                offset: vec![0.0; m],
                disturbance: vec!["0".into(); m],
                trigger: None,
            }
        })
        .collect();
    let (edges, pinning) = common::chain_with_chords(n, 50);
    let leader_dyn = if m == 1 {
        vec!["2*cos(0.1*pi*t)/(1 + exp(-t))*cos(t) + 0.2*sin(x)".to_string()]
    } else {
        vec!["x[1]".to_string(), "-x[0]".to_string()]
    };
    ScenarioDesc {
        m,
        t_end: 0.3,
        dt: 1e-3,
        recording: Recording {
            every: 1,
            trajectory: true,
            events: true,
        },
        settle_tol: 1e-2,
        events: Default::default(),
        definitions: vec![],
        leader: AgentDesc {
            dynamics: leader_dyn,
            x0: (0..m).map(|c| c as f64).collect(),
            offset: vec![0.0; m],
            disturbance: vec!["0".into(); m],
            trigger: None,
        },
        followers,
        follower_table: None,
        adjacency: None,
        edges: Some(edges),
        pinning,
        law: "local".into(),
        k: K,
        tau: TAU,
        trigger: preset::trigger_desc("sigma", Some("gap")),
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(a: &SimOutput, b: &SimOutput) {
    let (ta, tb) = (
        a.trajectory.as_ref().unwrap(),
        b.trajectory.as_ref().unwrap(),
    );
    assert!(ta.len() > 1000);
    for c in 0..a.m {
        assert_eq!(bits(&ta.x[c]), bits(&tb.x[c]), "x[{c}]");
        assert_eq!(bits(&ta.u[c]), bits(&tb.u[c]), "u[{c}]");
    }
    let (ea, eb) = (a.events.as_ref().unwrap(), b.events.as_ref().unwrap());
    assert!(ea.len() > a.n, "triggers fire after the first sample");
    assert_eq!(ea.agent, eb.agent);
    assert_eq!(bits(&ea.t), bits(&eb.t));
    // Debug text: equal NaNs (e.g. a settling time never reached) compare equal.
    assert_eq!(format!("{:?}", a.summary), format!("{:?}", b.summary));
}

#[test]
fn one_kind_in_lanes_equals_one_agent_at_a_time_m1() {
    // 1500 followers: groups of 375 per kind span several lane blocks and chunk edges.
    let batched = run(&swarm(1500, 1, false).build().unwrap()).unwrap();
    let single = run(&swarm(1500, 1, true).build().unwrap()).unwrap();
    assert_same(&batched, &single);
}

#[test]
fn one_kind_in_lanes_equals_one_agent_at_a_time_m2() {
    let batched = run(&swarm(301, 2, false).build().unwrap()).unwrap();
    let single = run(&swarm(301, 2, true).build().unwrap()).unwrap();
    assert_same(&batched, &single);
}

#[test]
fn a_chunk_of_lane_groups_and_small_kinds_equals_one_agent_at_a_time() {
    // Two of every 50 followers are kinds of their own, evaluated one by one in one call
    // beside the lane groups of the four shared kinds (and the leader) of their chunk.
    let mixed = run(&swarm_padded(1500, 1, |i| i % 50 < 2).build().unwrap()).unwrap();
    let single = run(&swarm(1500, 1, true).build().unwrap()).unwrap();
    assert_same(&mixed, &single);
}
