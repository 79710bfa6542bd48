//! The paper's example (Sinha & Mishra 2017, section V) as a ready scenario, with all its cases.

use core::f64::consts::PI;
use std::boxed::Box;
use std::string::String;
use std::sync::Arc;
use std::vec;
use std::vec::Vec;

use super::desc::TriggerDesc;
use super::error::SimError;
use super::graph::Graph;
use super::model::{FieldFn, FnModel, ForcingFn};
use super::scenario::{Law, Recording, ScenarioSpec};
use crate::expr::math::{cbrt, cos, exp, pow, sin};
use crate::rule::{SignalKind, SignalMode, TriggerParams};

/// The cases of section V of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Case {
    /// No disturbance.
    Nominal,
    /// `d_i = 0.3 sin(pi^2 t^2)` on every follower.
    Matched,
    /// Amplitude 9 (the paper's "mismatched" case; in a scalar fully actuated system it
    /// is matched too, only large).
    Mismatched,
    /// Formation offsets `alpha = (2, 4, -2, -4)` (ours: the paper gives none).
    Formation,
    /// Formation with the 0.3 disturbance.
    FormationMatched,
    /// Formation with the amplitude-9 disturbance.
    FormationMismatched,
}

impl Case {
    /// Every case, in the paper's order.
    pub const ALL: [Case; 6] = [
        Case::Nominal,
        Case::Matched,
        Case::Mismatched,
        Case::Formation,
        Case::FormationMatched,
        Case::FormationMismatched,
    ];

    /// The case's name (`nominal`, `matched`, `mismatched`, `formation`,
    /// `formation_matched`, `formation_mismatched`).
    pub fn name(&self) -> &'static str {
        match self {
            Case::Nominal => "nominal",
            Case::Matched => "matched",
            Case::Mismatched => "mismatched",
            Case::Formation => "formation",
            Case::FormationMatched => "formation_matched",
            Case::FormationMismatched => "formation_mismatched",
        }
    }

    /// Parses a case name.
    pub fn from_name(name: &str) -> Result<Case, SimError> {
        Case::ALL
            .iter()
            .copied()
            .find(|c| c.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Case::ALL.iter().map(|c| c.name()).collect();
                SimError::config(
                    "case",
                    std::format!("unknown case {name:?}; expected one of {names:?}"),
                )
            })
    }

    /// Disturbance amplitude on every follower (0 for none).
    pub fn amplitude(&self) -> f64 {
        match self {
            Case::Nominal | Case::Formation => 0.0,
            Case::Matched | Case::FormationMatched => constants::AMPLITUDE_MATCHED,
            Case::Mismatched | Case::FormationMismatched => constants::AMPLITUDE_MISMATCHED,
        }
    }

    /// Formation offsets of the four followers.
    pub fn offsets(&self) -> [f64; 4] {
        match self {
            Case::Formation | Case::FormationMatched | Case::FormationMismatched => {
                constants::FORMATION
            }
            _ => [0.0; 4],
        }
    }
}

/// The example's constants (the paper's section V): the one copy of the numbers, read by
/// the hand-written examples (`examples/paper_hardcoded.rs`, `swarm_hardcoded.rs`) and,
/// through the binding's `_etsmc.PAPER`, by `etsmc.presets` and `etsmc.compare`.
pub mod constants {
    /// Adjacency among followers 1..4, row-major (`a_ij > 0`: i receives from j).
    pub const ADJACENCY: [f64; 16] = [
        0.0, 0.0, 1.0, 0.0, //
        0.0, 0.0, 0.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0,
    ];
    /// Pinning gains.
    pub const PINNING: [f64; 4] = [1.0, 1.0, 0.0, 0.0];
    /// Initial states, leader first.
    pub const X0: [f64; 5] = [0.0, 10.0, -7.0, 4.0, -9.0];
    /// Gain of the reaching law.
    pub const K: f64 = 15.0;
    /// Exponent of the reaching law.
    pub const TAU: f64 = 0.5;
    /// Trigger weights.
    pub const G1: f64 = 0.8;
    /// Trigger weights.
    pub const G2: f64 = 0.8;
    /// Constant threshold.
    pub const C0: f64 = 1e-4;
    /// Decaying threshold.
    pub const C1: f64 = 0.2499;
    /// Decay rate.
    pub const BETA: f64 = 1.0;
    /// Final time of the figures.
    pub const T_END: f64 = 10.0;
    /// Step.
    pub const DT: f64 = 1e-4;
    /// Formation offsets of the `formation*` cases (ours: the paper gives none).
    pub const FORMATION: [f64; 4] = [2.0, 4.0, -2.0, -4.0];
    /// Disturbance amplitude of the `matched` cases: `d_i = 0.3 sin(pi^2 t^2)`.
    pub const AMPLITUDE_MATCHED: f64 = 0.3;
    /// Disturbance amplitude of the `mismatched` cases.
    pub const AMPLITUDE_MISMATCHED: f64 = 9.0;
}

/// The leader's nominal velocity `v0 = u0(t) cos t + 0.2 sin x0`,
/// `u0 = 2 cos(0.1 pi t) / (1 + exp(-t))`.
pub fn leader_velocity(t: f64, x: f64) -> f64 {
    let u0 = 2.0 * cos(0.1 * PI * t) / (1.0 + exp(-t));
    u0 * cos(t) + 0.2 * sin(x)
}

/// The followers' drifts `f_1..f_4` (`i` in 1..=4).
pub fn follower_drift(i: usize, t: f64, x: f64) -> f64 {
    match i {
        1 => 0.1 * cbrt(sin(x)) + pow(cos(2.0 * PI * t), 2.0) + exp(-t),
        2 => 0.1 * sin(x) + cos(2.0 * PI * t),
        3 => -x * cos(t) - sin(x) - cos(x),
        _ => sin(x) + cos(exp(-x * t)),
    }
}

/// The scenario of the paper's example for `case`: law `paper`, trigger `sinha2017` on
/// the tracking error level, `t_end = 10`, `dt = 1e-4`.
pub fn sinha2017(case: Case) -> ScenarioSpec {
    use constants::*;
    let graph = Graph::from_dense(4, &ADJACENCY, &PINNING).expect("the paper's graph is valid");
    let trigger = TriggerParams::sinha2017(G1, G2, C0, C1, BETA)
        .and_then(|p| p.with_signal(SignalKind::Tracking, SignalMode::Level))
        .expect("the paper's trigger is valid");
    let mut drifts: Vec<FieldFn> = vec![Box::new(|t, x, out| out[0] = leader_velocity(t, x[0]))];
    for i in 1..=4 {
        drifts.push(Box::new(move |t, x, out| {
            out[0] = follower_drift(i, t, x[0])
        }));
    }
    let amp = case.amplitude();
    let mut disturbances: Vec<Option<ForcingFn>> = vec![None];
    for _ in 1..=4 {
        disturbances.push((amp != 0.0).then(|| {
            Box::new(move |t: f64, out: &mut [f64]| out[0] = amp * sin(PI * PI * t * t))
                as ForcingFn
        }));
    }
    ScenarioSpec {
        m: 1,
        t_end: T_END,
        dt: DT,
        recording: Recording::default(),
        settle_tol: 1e-2,
        graph,
        law: Law::Paper,
        k: K,
        tau: TAU,
        triggers: vec![trigger; 4].into(),
        x0: X0.to_vec(),
        offsets: case.offsets().to_vec(),
        model: Arc::new(FnModel::new(drifts, disturbances)),
    }
}

/// The paper's trigger, eq. (27) with its numbers (`g1 = g2 = 0.8`, `c0 = 1e-4`,
/// `c1 = 0.2499`, `beta = 1`), as the table of a scenario file on `signal`
/// (`tracking | sigma`) in `mode` (`level | gap`, `None` for the rule's default).
pub fn trigger_desc(signal: &str, mode: Option<&str>) -> TriggerDesc {
    use constants::*;
    let params = [
        ("g1", G1),
        ("g2", G2),
        ("c0", C0),
        ("c1", C1),
        ("beta", BETA),
    ];
    TriggerDesc {
        rule: String::from("sinha2017"),
        params: params.iter().map(|&(k, v)| (String::from(k), v)).collect(),
        signal: String::from(signal),
        mode: mode.map(String::from),
        min_interval: 0.0,
        max_interval: f64::INFINITY,
        own: None,
    }
}

/// All case names.
pub fn case_names() -> Vec<String> {
    Case::ALL.iter().map(|c| String::from(c.name())).collect()
}
