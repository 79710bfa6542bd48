//! A validated scenario: graph, law, triggers, initial states, offsets, model, timing.
//! Everything is checked once, in [`Scenario::new`]; the harness then cannot fail on
//! configuration.

use std::format;
use std::string::String;
use std::sync::Arc;
use std::vec::Vec;

use super::error::SimError;
use super::events::Events;
use super::graph::Graph;
use super::model::Model;
use super::path::FieldPath;
use crate::local::LocalLaw;
use crate::reaching::ReachingLaw;
use crate::rule::{Rule, TriggerParams};

/// Above this many followers the centralized laws (which solve with a dense LU of H)
/// are refused; the distributed `local` law has no limit.
pub const DENSE_LIMIT: usize = 4000;

/// A number for a message: as Rust prints it between 1e-5 and 1e15, in scientific
/// notation outside (`{}` writes every digit: `1e308` and a step count of `t_end / dt`
/// would be 309 digits long).
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-5..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The control law (README, "Where we deviate from the paper, and why").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Law {
    /// Eq. (13) as printed: `u = -H^-1 (r(sigma) + F - 1 v0)`.
    Paper,
    /// Exact model cancellation: `u = -F + 1 v0 - H^-1 r(sigma)`.
    Cancel,
    /// Distributed: each agent uses its own model and its neighbours' broadcasts.
    Local,
}

impl Law {
    /// The name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Paper => "paper",
            Law::Cancel => "cancel",
            Law::Local => "local",
        }
    }
}

/// What the run keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recording {
    /// Record the trajectory at `t = 0` and every `every` steps (`>= 1`).
    pub every: usize,
    /// Keep the trajectory (`false`: summary and events only).
    pub trajectory: bool,
    /// Keep the event log (`false` together with `trajectory = false`: O(N) memory).
    pub events: bool,
}

impl Default for Recording {
    fn default() -> Self {
        Self {
            every: 1,
            trajectory: true,
            events: true,
        }
    }
}

/// Everything a scenario is made of, before validation. Agent 0 is the leader;
/// vectors of states are flat, agent-major (`x0[i * m + c]`).
pub struct ScenarioSpec {
    /// State dimension `m >= 1`.
    pub m: usize,
    /// Final time, `> 0`.
    pub t_end: f64,
    /// Step, `0 < dt <= t_end`.
    pub dt: f64,
    /// What to keep.
    pub recording: Recording,
    /// Tolerance of the settling time in the summary, `> 0`.
    pub settle_tol: f64,
    /// The graph among followers and the pinning.
    pub graph: Graph,
    /// The control law.
    pub law: Law,
    /// `K > 0`.
    pub k: f64,
    /// `tau in (0, 1)`.
    pub tau: f64,
    /// One trigger per follower (`triggers[i]` for follower i + 1).
    pub triggers: Vec<TriggerParams<f64>>,
    /// Initial states of the leader and the N followers, `(N + 1) * m` values.
    pub x0: Vec<f64>,
    /// Formation offsets of the followers, `N * m` values.
    pub offsets: Vec<f64>,
    /// Drifts and disturbances.
    pub model: Arc<dyn Model>,
}

/// A validated scenario, ready to run any number of times.
pub struct Scenario {
    pub(crate) m: usize,
    pub(crate) dt: f64,
    pub(crate) steps: usize,
    pub(crate) recording: Recording,
    pub(crate) settle_tol: f64,
    pub(crate) graph: Graph,
    pub(crate) law: Law,
    pub(crate) reaching: ReachingLaw<f64>,
    /// The distinct trigger parameters, and the index into them of each follower's.
    trigger_kinds: Vec<TriggerParams<f64>>,
    trigger_of: Vec<u32>,
    pub(crate) x0: Vec<f64>,
    pub(crate) offsets: Vec<f64>,
    pub(crate) model: Arc<dyn Model>,
    /// Sampled (the default) or located events.
    pub(crate) events: Events,
}

fn finite_all(field: &str, v: &[f64], m: usize) -> Result<(), SimError> {
    for (k, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            let path = if m == 1 {
                format!("{field}[{}]", k / m)
            } else {
                format!("{field}[{}][{}]", k / m, k % m)
            };
            return Err(SimError::config(path, format!("must be finite, got {x}")));
        }
    }
    Ok(())
}

impl Scenario {
    /// Validates every field; the error names the first offending one.
    pub fn new(spec: ScenarioSpec) -> Result<Scenario, SimError> {
        let ScenarioSpec {
            m,
            t_end,
            dt,
            recording,
            settle_tol,
            graph,
            law,
            k,
            tau,
            triggers,
            x0,
            offsets,
            model,
        } = spec;
        let n = graph.len();
        if m == 0 {
            return Err(SimError::config("m", "state dimension must be >= 1, got 0"));
        }
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(SimError::config(
                "simulation.t_end",
                format!("must be finite and > 0, got {}", num(t_end)),
            ));
        }
        if !(dt.is_finite() && dt > 0.0 && dt <= t_end) {
            return Err(SimError::config(
                "simulation.dt",
                format!(
                    "must be finite, > 0 and <= t_end = {}, got {}",
                    num(t_end),
                    num(dt)
                ),
            ));
        }
        let steps = (t_end / dt).round();
        if steps > 1e12 {
            return Err(SimError::config(
                "simulation.dt",
                format!(
                    "t_end / dt = {} steps is too many (at most 1e12)",
                    num(steps)
                ),
            ));
        }
        let steps = (steps as usize).max(1);
        if recording.every == 0 {
            return Err(SimError::config(
                "simulation.record_every",
                "must be >= 1, got 0",
            ));
        }
        if !(settle_tol.is_finite() && settle_tol > 0.0) {
            return Err(SimError::config(
                "simulation.settle_tol",
                format!("must be finite and > 0, got {settle_tol}"),
            ));
        }
        let reaching = ReachingLaw::new(k, tau).map_err(|e| SimError::at("controller", e))?;
        if triggers.len() != n {
            return Err(SimError::config(
                "trigger",
                format!(
                    "needs one trigger per follower: {n}, got {}",
                    triggers.len()
                ),
            ));
        }
        if x0.len() != (n + 1) * m {
            return Err(SimError::config(
                "x0",
                format!(
                    "needs (N + 1) * m = {} initial values (leader first), got {}",
                    (n + 1) * m,
                    x0.len()
                ),
            ));
        }
        finite_all("x0", &x0, m)?;
        if offsets.len() != n * m {
            return Err(SimError::config(
                "offset",
                format!("needs N * m = {} offsets, got {}", n * m, offsets.len()),
            ));
        }
        finite_all("offset", &offsets, m)?;
        if model.agents() != n + 1 {
            return Err(SimError::config(
                "dynamics",
                format!(
                    "the model describes {} agents, the graph has N + 1 = {}",
                    model.agents(),
                    n + 1
                ),
            ));
        }
        graph.require_reachable()?;
        if law != Law::Local && n > DENSE_LIMIT {
            return Err(SimError::config(
                "controller.law",
                format!(
                    "law '{}' solves with a dense H for N = {n} > {DENSE_LIMIT} followers; use law = \"local\" for large swarms",
                    law.name()
                ),
            ));
        }
        if law == Law::Local {
            // Checked once here; the harness rebuilds each follower's law on the fly
            // (`Scenario::local_law`) instead of keeping N of them.
            for (i, p) in triggers.iter().enumerate() {
                LocalLaw::new(
                    reaching,
                    graph.in_degree()[i],
                    graph.pinning()[i],
                    p.signal(),
                )
                .map_err(|e| {
                    SimError::at(
                        FieldPath::root()
                            .key("followers")
                            .index(i + 1)
                            .key("trigger"),
                        e,
                    )
                })?;
            }
        }
        let (trigger_kinds, trigger_of) = trigger_kinds(&triggers);
        drop(triggers);
        Ok(Scenario {
            m,
            dt,
            steps,
            recording,
            settle_tol,
            graph,
            law,
            reaching,
            trigger_kinds,
            trigger_of,
            x0,
            offsets,
            model,
            events: Events::Sampled,
        })
    }

    /// The scenario with its triggers evaluated as `events` says (a new scenario is
    /// sampled); a located one is checked: its numbers, and at most
    /// [`LOCATED_LIMIT`](super::events::LOCATED_LIMIT) followers.
    pub fn with_events(mut self, events: Events) -> Result<Scenario, SimError> {
        if let Events::Located(p) = &events {
            p.check(self.followers())?;
        }
        self.events = events;
        Ok(self)
    }

    /// Sampled or located events.
    pub fn events(&self) -> Events {
        self.events
    }

    /// Number of followers N.
    pub fn followers(&self) -> usize {
        self.graph.len()
    }

    /// State dimension m.
    pub fn m(&self) -> usize {
        self.m
    }

    /// The step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of steps `n = round(t_end / dt)`.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The control law.
    pub fn law(&self) -> Law {
        self.law
    }

    /// What the run keeps.
    pub fn recording(&self) -> Recording {
        self.recording
    }

    /// The trigger of follower `i` (0-based, `i < N`).
    #[inline]
    pub fn trigger(&self, i: usize) -> &TriggerParams<f64> {
        &self.trigger_kinds[self.trigger_kind(i)]
    }

    /// The distinct trigger parameters of the followers.
    pub(crate) fn trigger_kinds(&self) -> &[TriggerParams<f64>] {
        &self.trigger_kinds
    }

    /// The index into [`Scenario::trigger_kinds`] of follower `i`'s parameters.
    #[inline]
    pub(crate) fn trigger_kind(&self, i: usize) -> usize {
        self.trigger_of[i] as usize
    }

    /// [`Scenario::trigger_kind`] of every follower.
    #[inline]
    pub(crate) fn trigger_of(&self) -> &[u32] {
        &self.trigger_of
    }

    /// The local law of follower `i` (0-based), as validated by [`Scenario::new`].
    #[inline]
    pub(crate) fn local_law(&self, i: usize) -> LocalLaw<f64> {
        LocalLaw::unchecked(
            self.reaching,
            self.graph.in_degree()[i],
            self.graph.pinning()[i],
            self.trigger(i).signal(),
        )
    }

    /// The graph report, with `beta` of the first `sinha2017` trigger checked against
    /// `(0, lambda_2)`.
    pub fn report(&self) -> super::graph::GraphReport {
        let beta = self.trigger_kinds.iter().find_map(|p| match p.rule() {
            Rule::Sinha2017 { beta, .. } => Some(*beta),
            _ => None,
        });
        self.graph.report(beta)
    }

    /// A short description for logs.
    pub fn describe(&self) -> String {
        format!(
            "{} followers, m = {}, law {}, {} steps of dt = {}",
            self.followers(),
            self.m,
            self.law.name(),
            self.steps,
            self.dt
        )
    }
}

/// The distinct parameters of `triggers` and the index of each entry's among them. Runs of
/// equal parameters and the last few distinct ones are recognized (a swarm has a few
/// kinds); anything else is kept as a new entry, so the cost stays O(N).
fn trigger_kinds(triggers: &[TriggerParams<f64>]) -> (Vec<TriggerParams<f64>>, Vec<u32>) {
    const RECENT: usize = 16;
    let mut kinds: Vec<TriggerParams<f64>> = Vec::new();
    let of = triggers
        .iter()
        .map(|p| {
            let from = kinds.len().saturating_sub(RECENT);
            let found = kinds[from..].iter().rposition(|k| k == p).map(|q| q + from);
            found.unwrap_or_else(|| {
                kinds.push(*p);
                kinds.len() - 1
            }) as u32
        })
        .collect();
    (kinds, of)
}
