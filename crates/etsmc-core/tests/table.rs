//! The followers as a table (kinds + columns) describe the same scenario as the list of
//! followers: the runs agree to the last bit, and bad tables are refused with the field
//! named.
#![cfg(feature = "sim")]

mod common;

use etsmc_core::sim::preset::{
    self,
    constants::{K, TAU},
};
use etsmc_core::sim::{
    AgentDesc, FollowerKind, FollowerTable, Recording, ScenarioDesc, SimError, TriggerDesc, run,
};

const M: usize = 2;
const N: usize = 60;

fn kinds() -> Vec<FollowerKind> {
    let periodic = TriggerDesc {
        rule: "periodic".into(),
        params: vec![("h".into(), 4e-3)],
        signal: "sigma".into(),
        mode: None,
        min_interval: 0.0,
        max_interval: f64::INFINITY,
        own: None,
    };
    vec![
        FollowerKind {
            dynamics: vec!["x[1]".into(), "-sin(x[0]) - 0.2*x[1] + cos(t)".into()],
            disturbance: vec!["0".into(), "0.1*sin(3*t)".into()],
            trigger: None,
        },
        FollowerKind {
            dynamics: vec!["-x[0] + x[1]".into(), "atan2(x[0], 2 + x[1]) - x[1]".into()],
            disturbance: vec!["0".into(), "0".into()],
            trigger: Some(periodic),
        },
        FollowerKind {
            dynamics: vec!["max(x[0], -1) - x[1]".into(), "min(x[1], 1)*exp(-t)".into()],
            disturbance: vec!["0".into(), "0".into()],
            trigger: None,
        },
    ]
}

/// Follower i's kind (not cyclic, so that kinds are interleaved irregularly), state and
/// offset.
fn kind_of(i: usize) -> u32 {
    ((i * i + 3 * i) % 7 % 3) as u32
}

fn x0(i: usize, c: usize) -> f64 {
    ((i * 7 + c * 3) % 19) as f64 - 9.0
}

fn offset(i: usize, c: usize) -> f64 {
    0.25 * ((i + c) % 4) as f64
}

fn base() -> ScenarioDesc {
    let (edges, pinning) = common::chain_with_chords(N, 20);
    ScenarioDesc {
        m: M,
        t_end: 0.2,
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
            dynamics: vec!["x[1]".into(), "-x[0]".into()],
            x0: vec![0.0, 1.0],
            offset: vec![0.0; M],
            disturbance: vec!["0".into(); M],
            trigger: None,
        },
        followers: vec![],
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

fn as_list() -> ScenarioDesc {
    let kinds = kinds();
    let mut d = base();
    d.followers = (0..N)
        .map(|i| {
            let k = &kinds[kind_of(i) as usize];
            AgentDesc {
                dynamics: k.dynamics.clone(),
                x0: (0..M).map(|c| x0(i, c)).collect(),
                offset: (0..M).map(|c| offset(i, c)).collect(),
                disturbance: k.disturbance.clone(),
                trigger: k.trigger.clone(),
            }
        })
        .collect();
    d
}

fn as_table() -> ScenarioDesc {
    let mut d = base();
    d.follower_table = Some(FollowerTable {
        kinds: kinds(),
        kind: (0..N).map(kind_of).collect(),
        x0: (0..N).flat_map(|i| (0..M).map(move |c| x0(i, c))).collect(),
        offset: (0..N)
            .flat_map(|i| (0..M).map(move |c| offset(i, c)))
            .collect(),
    });
    d
}

#[test]
fn a_table_runs_as_the_list_it_stands_for() {
    let (list, table) = (run(&as_list().build().unwrap()).unwrap(), {
        let sc = as_table().build().unwrap();
        assert_eq!(sc.followers(), N);
        run(&sc).unwrap()
    });
    let events = list.events.as_ref().unwrap();
    assert!(events.len() > 2 * N, "triggers fire after the first sample");
    // Kind 1's periodic trigger fires every 4 steps from t = 0: 51 events in 0.2 s.
    let i = (0..N).find(|&i| kind_of(i) == 1).unwrap();
    let fired = events
        .agent
        .iter()
        .filter(|&&a| a as usize == i + 1)
        .count();
    assert_eq!(fired, 51);
    // Debug text: exact decimal forms of every number; equal NaNs compare equal.
    assert_eq!(format!("{list:?}"), format!("{table:?}"));
}

fn config_field(d: &ScenarioDesc) -> String {
    match d.build() {
        Err(SimError::Config { field, .. }) => field.to_string(),
        Err(SimError::Expression { field, .. }) => field.to_string(),
        Err(e) => panic!("expected a config error, got {e:?}"),
        Ok(_) => panic!("expected a config error, got a scenario"),
    }
}

fn with_table(change: impl FnOnce(&mut FollowerTable)) -> ScenarioDesc {
    let mut d = as_table();
    change(d.follower_table.as_mut().unwrap());
    d
}

#[test]
fn bad_tables_name_the_field() {
    let short = with_table(|t| {
        t.x0.pop();
    });
    assert_eq!(config_field(&short), "followers.x0");
    let long = with_table(|t| t.offset.push(0.0));
    assert_eq!(config_field(&long), "followers.offset");
    let nan = with_table(|t| t.x0[2 * 7 + 1] = f64::NAN);
    assert_eq!(config_field(&nan), "followers[8].x0[1]");
    let kind = with_table(|t| t.kind[9] = 3);
    assert_eq!(config_field(&kind), "followers[10].kind");
    let none = with_table(|t| t.kinds.clear());
    assert_eq!(config_field(&none), "followers.kinds");
    let src = with_table(|t| t.kinds[2].dynamics[1] = "x[1] + foo".into());
    assert_eq!(config_field(&src), "followers.kinds[2].dynamics[1]");
    let dist = with_table(|t| t.kinds[0].disturbance = vec!["0".into()]);
    assert_eq!(config_field(&dist), "followers.kinds[0].disturbance");
    let rule = with_table(|t| t.kinds[1].trigger.as_mut().unwrap().rule = "often".into());
    assert_eq!(config_field(&rule), "followers.kinds[1].trigger.rule");
    let mut both = as_table();
    both.followers = as_list().followers;
    assert_eq!(config_field(&both), "followers");
    let empty = with_table(|t| {
        t.kind.clear();
        t.x0.clear();
        t.offset.clear();
    });
    assert_eq!(config_field(&empty), "followers");
}

#[test]
fn estimates_of_huge_runs_saturate_instead_of_wrapping() {
    // 2 * 10^5 followers of m = 4 on a chain, 10^12 steps, full recording: the
    // trajectory alone is 10^12 * (2 * 10^5 + 1) * 140 bytes, above u64::MAX.
    let (n, m) = (200_000usize, 4usize);
    let mut d = base();
    d.m = m;
    d.t_end = 1000.0;
    d.dt = 1e-9;
    d.leader.dynamics = vec!["0".into(); m];
    d.leader.x0 = vec![0.0; m];
    d.leader.offset = vec![0.0; m];
    d.leader.disturbance = vec!["0".into(); m];
    d.edges = Some((2..=n).map(|i| (i, i - 1, 1.0)).collect());
    d.pinning = core::iter::once(1.0)
        .chain(core::iter::repeat_n(0.0, n - 1))
        .collect();
    d.trigger.signal = "sigma".into();
    d.follower_table = Some(FollowerTable {
        kinds: vec![FollowerKind {
            dynamics: vec!["-x[0]".into(), "0".into(), "0".into(), "0".into()],
            disturbance: vec!["0".into(); m],
            trigger: None,
        }],
        kind: vec![0; n],
        x0: vec![1.0; n * m],
        offset: vec![0.0; n * m],
    });
    let est = d.build().unwrap().estimate();
    assert_eq!(est.trajectory_bytes, u64::MAX);
    assert_eq!(est.total_bytes(), u64::MAX);
    assert!(est.working_bytes < 1 << 40, "the working state is not huge");
}
