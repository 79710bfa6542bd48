//! The agents' right-hand sides as the harness sees them: nominal drifts and
//! disturbances of the leader (agent 0) and the followers (1..N).

use std::boxed::Box;

use crate::expr::Packed;
use std::string::String;
use std::vec::Vec;

/// A vector field `out = g(t, x)` given as a Rust closure.
pub type FieldFn = Box<dyn Fn(f64, &[f64], &mut [f64]) + Send + Sync>;
/// A forcing `out = d(t)` given as a Rust closure.
pub type ForcingFn = Box<dyn Fn(f64, &mut [f64]) + Send + Sync>;

/// All right-hand-side pieces of a scenario. Agent 0 is the leader.
///
/// The harness calls [`Model::prepare`] once per stage time and then evaluates every
/// agent at that time with the same `cache`, so a model can compute quantities that
/// depend on time only once for all agents.
pub trait Model: Send + Sync {
    /// Number of agents described, leader included (N + 1).
    fn agents(&self) -> usize;
    /// Length of the per-stage cache.
    fn cache_len(&self) -> usize {
        0
    }
    /// Fills the cache for time `t`.
    fn prepare(&self, _t: f64, _cache: &mut [f64]) {}
    /// [`Model::prepare`] at two times at once (a step's midpoint and end): `first` for
    /// `times[0]`, `second` for `times[1]`, the same values. The default prepares one
    /// after the other.
    fn prepare_two(&self, times: [f64; 2], first: &mut [f64], second: &mut [f64]) {
        self.prepare(times[0], first);
        self.prepare(times[1], second);
    }
    /// Nominal drift: `v0(t, x0)` for agent 0, `f_i(t, x_i)` for follower `i`.
    fn drift(&self, agent: usize, t: f64, x: &[f64], cache: &[f64], out: &mut [f64]);
    /// Agents of equal kind have drifts that [`Model::drift_lanes`] evaluates together
    /// (e.g. one compiled program). The default puts every agent in a kind of its own.
    fn kind(&self, agent: usize) -> u32 {
        agent as u32
    }
    /// Drifts of `agents` (all of one [`Model::kind`]) at time `t`: agent `agents[l]` is
    /// at `x[l m..(l + 1) m]` and its drift goes to `out[l m..(l + 1) m]`. Must equal
    /// [`Model::drift`] agent by agent, bit for bit; the default is [`Model::drift_each`].
    fn drift_lanes(&self, agents: &[u32], t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        self.drift_each(agents, t, x, cache, out);
    }
    /// Drifts of `agents` (of any kinds, each evaluated alone) at time `t`, laid out as in
    /// [`Model::drift_lanes`]. Must equal [`Model::drift`] agent by agent, bit for bit;
    /// the default calls it. A model can save the per-call setup here (the harness passes
    /// the agents of small kinds, e.g. all of the paper's five, in one call).
    fn drift_each(&self, agents: &[u32], t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        let m = x.len() / agents.len().max(1);
        for (l, &a) in agents.iter().enumerate() {
            let r = l * m..(l + 1) * m;
            self.drift(a as usize, t, &x[r.clone()], cache, &mut out[r]);
        }
    }
    /// The drifts of `agents` (of any kinds, laid out as in [`Model::drift_each`]) as one
    /// program, if the model has one: the harness then evaluates them with it instead of
    /// [`Model::drift_each`], with the same bits. The default has none.
    fn pack(&self, _agents: &[u32]) -> Option<Packed> {
        None
    }
    /// Disturbance `d_i(t)` (agent 0: the leader's). Writes zeros when there is none.
    fn disturbance(&self, agent: usize, t: f64, cache: &[f64], out: &mut [f64]);
    /// `false` when agent `agent` has no disturbance (lets the harness skip it).
    fn is_disturbed(&self, agent: usize) -> bool;

    /// Where agent `agent`'s drift comes from, for error messages (e.g. the field and
    /// source of its expression); `None` when the model cannot say.
    fn describe(&self, _agent: usize) -> Option<String> {
        None
    }

    /// [`Model::describe`] for agent `agent`'s disturbance.
    fn describe_disturbance(&self, _agent: usize) -> Option<String> {
        None
    }
}

/// A [`Model`] made of Rust closures, one drift and an optional disturbance per agent.
pub struct FnModel {
    drifts: Vec<FieldFn>,
    disturbances: Vec<Option<ForcingFn>>,
}

impl FnModel {
    /// `drifts[0]` is the leader's nominal velocity, `drifts[i]` follower i's drift;
    /// `disturbances` has the same length (`None`: undisturbed).
    pub fn new(drifts: Vec<FieldFn>, disturbances: Vec<Option<ForcingFn>>) -> Self {
        Self {
            drifts,
            disturbances,
        }
    }
}

impl Model for FnModel {
    fn agents(&self) -> usize {
        self.drifts.len()
    }

    #[inline]
    fn drift(&self, agent: usize, t: f64, x: &[f64], _cache: &[f64], out: &mut [f64]) {
        (self.drifts[agent])(t, x, out)
    }

    #[inline]
    fn disturbance(&self, agent: usize, t: f64, _cache: &[f64], out: &mut [f64]) {
        match &self.disturbances[agent] {
            Some(d) => d(t, out),
            None => out.fill(0.0),
        }
    }

    #[inline]
    fn is_disturbed(&self, agent: usize) -> bool {
        self.disturbances.get(agent).is_some_and(|d| d.is_some())
    }
}
