//! A [`Model`] whose drifts and disturbances are compiled expressions (docs/scenario.md).
//! Time-only sub-expressions (e.g. `cos(2*pi*t)`) are computed once per stage for all
//! agents through the shared slot table of [`ExprSet`].

use std::collections::HashMap;
use std::string::String;
use std::vec::Vec;

use super::model::Model;
use crate::expr::{ExprError, ExprId, ExprSet, Packed, Stack, names_in};

/// Sources of one kind of agent's expressions, one string per state component. Agents of
/// one kind share these (the leader is a kind of its own).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentExprs {
    /// Field path prefix for errors, e.g. `followers[2]`, `followers.kinds[0]` or `leader`.
    pub path: String,
    /// Drift (leader: nominal velocity) per component.
    pub dynamics: Vec<String>,
    /// Disturbance per component (`"0"` for none).
    pub disturbance: Vec<String>,
}

/// Compiled right-hand sides of all agents.
pub struct ExprModel {
    set: ExprSet,
    m: usize,
    /// Per source kind (the entries of `kinds` given to [`ExprModel::new`]), m ids each.
    drift: Vec<ExprId>,
    dist: Vec<ExprId>,
    disturbed: Vec<bool>,
    /// Batch kind of each source kind: source kinds with the same drift programs share one.
    batch: Vec<u32>,
    /// Source kind of each agent.
    of: Vec<u32>,
    /// The drift ids of every agent, m per agent (`ids(&drift, a)` laid out by agent, so
    /// that [`Model::drift_each`] finds an agent's programs with one look-up).
    drift_of: Vec<ExprId>,
    /// Per source kind: its field path, its drift's and its disturbance's sources (for
    /// messages).
    sources: Vec<(String, Vec<String>, Vec<String>)>,
    /// The definitions as given (name, source), for messages.
    definitions: Vec<(String, String)>,
    /// The slots at two times as one program ([`Model::prepare_two`]).
    two_times: Option<Packed>,
}

impl ExprModel {
    /// Compiles every expression once: `kinds` are the distinct sources, `of[a]` the kind
    /// of agent `a` (`of[0]` is the leader's; every entry `< kinds.len()`, checked).
    ///
    /// # Errors
    ///
    /// The first expression that does not compile (named by its kind's `path`), a
    /// disturbance that depends on `x`, or an agent whose kind is out of range (field
    /// `kinds`; [`ScenarioDesc::build`](super::ScenarioDesc::build) checks this first).
    pub fn new(
        m: usize,
        definitions: &[(String, String)],
        kinds: &[AgentExprs],
        of: Vec<u32>,
    ) -> Result<ExprModel, ExprError> {
        if let Some(a) = of.iter().position(|&k| k as usize >= kinds.len()) {
            return Err(ExprError {
                field: String::from("kinds"),
                column: 1,
                message: std::format!(
                    "agent {a} has kind {}, but there are {} kinds",
                    of[a],
                    kinds.len()
                ),
            });
        }
        let mut set = ExprSet::new(m, definitions)?;
        let mut drift = Vec::with_capacity(kinds.len() * m);
        let mut dist = Vec::with_capacity(kinds.len() * m);
        let mut disturbed = Vec::with_capacity(kinds.len());
        // Each distinct source is compiled once (errors name the first field that uses it).
        let mut compiled: HashMap<&str, ExprId> = HashMap::new();
        let mut time_only: HashMap<&str, ExprId> = HashMap::new();
        for a in kinds {
            let mut any = false;
            for c in 0..m {
                let suffix = |name: &str| {
                    if m == 1 {
                        std::format!("{}.{name}", a.path)
                    } else {
                        std::format!("{}.{name}[{c}]", a.path)
                    }
                };
                let src = a.dynamics[c].as_str();
                let id = match compiled.get(src) {
                    Some(&id) => id,
                    None => {
                        let id = set.add(&suffix("dynamics"), src)?;
                        compiled.insert(src, id);
                        id
                    }
                };
                drift.push(id);
                let src = a.disturbance[c].as_str();
                let id = match time_only.get(src) {
                    Some(&id) => id,
                    None => {
                        let field = suffix("disturbance");
                        let id = set.add(&field, src)?;
                        if !set.is_time_only(id) {
                            return Err(ExprError {
                                field,
                                column: 1,
                                message: String::from(
                                    "a disturbance may depend on t only, not on x",
                                ),
                            });
                        }
                        time_only.insert(src, id);
                        id
                    }
                };
                any |= set.constant(id) != Some(0.0);
                dist.push(id);
            }
            disturbed.push(any);
        }
        set.share_time_slots()?;
        let mut batch_of: HashMap<&[ExprId], u32> = HashMap::new();
        let batch = drift
            .chunks(m.max(1))
            .map(|ids| {
                let next = batch_of.len() as u32;
                *batch_of.entry(ids).or_insert(next)
            })
            .collect();
        let drift_of = of
            .iter()
            .flat_map(|&k| drift[k as usize * m..(k as usize + 1) * m].iter().copied())
            .collect();
        Ok(ExprModel {
            two_times: set.pack_times(2),
            set,
            m,
            drift_of,
            drift,
            dist,
            disturbed,
            batch,
            of,
            sources: kinds
                .iter()
                .map(|k| (k.path.clone(), k.dynamics.clone(), k.disturbance.clone()))
                .collect(),
            definitions: definitions.to_vec(),
        })
    }

    /// `followers[3].dynamics = "log(x - 10)"` (`name` = `dynamics`) for agent `agent`,
    /// with `(definitions.q = "...")` for the definitions `sources` use.
    fn show(&self, agent: usize, name: &str, sources: &[String]) -> Option<String> {
        let (path, ..) = self.sources.get(*self.of.get(agent)? as usize)?;
        // A list's followers share the kind of the first with their sources: name this one.
        let path = if path.starts_with("followers[") {
            std::format!("followers[{agent}]")
        } else {
            path.clone()
        };
        let shown: Vec<String> = sources.iter().map(|d| std::format!("{d:?}")).collect();
        let value = if shown.len() == 1 {
            shown[0].clone()
        } else {
            std::format!("[{}]", shown.join(", "))
        };
        let mut text = std::format!("{path}.{name} = {value}");
        let used = self.definitions_used(sources);
        if !used.is_empty() {
            let defs: Vec<String> = used
                .iter()
                .map(|(n, src)| std::format!("definitions.{n} = {src:?}"))
                .collect();
            text.push_str(&std::format!(" ({})", defs.join(", ")));
        }
        Some(text)
    }

    /// The definitions `sources` use, directly or through other definitions, in order of
    /// first use.
    fn definitions_used(&self, sources: &[String]) -> Vec<&(String, String)> {
        let mut used: Vec<&(String, String)> = Vec::new();
        let mut pending: Vec<String> = sources.iter().flat_map(|s| names_in(s)).collect();
        pending.reverse();
        while let Some(name) = pending.pop() {
            let Some(def) = self.definitions.iter().find(|d| d.0 == name) else {
                continue;
            };
            if used.iter().any(|u| u.0 == name) {
                continue;
            }
            used.push(def);
            let mut inner = names_in(&def.1);
            inner.reverse();
            pending.extend(inner);
        }
        used
    }

    /// The drift (or disturbance) ids of agent `a`.
    #[inline]
    fn ids<'s>(&self, table: &'s [ExprId], a: usize) -> &'s [ExprId] {
        let k = self.of[a] as usize;
        &table[k * self.m..(k + 1) * self.m]
    }
}

impl Model for ExprModel {
    fn agents(&self) -> usize {
        self.of.len()
    }

    fn cache_len(&self) -> usize {
        self.set.time_slots()
    }

    #[inline]
    fn prepare(&self, t: f64, cache: &mut [f64]) {
        self.set.prepare(t, cache);
    }

    fn prepare_two(&self, times: [f64; 2], first: &mut [f64], second: &mut [f64]) {
        let n = self.set.time_slots();
        match &self.two_times {
            // (Shorter caches get what `prepare` gives them, one at a time.)
            Some(p) if first.len() >= n && second.len() >= n => {
                p.run_with(0.0, &times, &[], |i, v| match i.checked_sub(n) {
                    None => first[i] = v,
                    Some(j) => second[j] = v,
                });
            }
            _ => {
                self.prepare(times[0], first);
                self.prepare(times[1], second);
            }
        }
    }

    #[inline]
    fn drift(&self, agent: usize, t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        for (o, &id) in out.iter_mut().zip(self.ids(&self.drift, agent)) {
            *o = self.set.eval(id, t, x, cache);
        }
    }

    fn kind(&self, agent: usize) -> u32 {
        self.of
            .get(agent)
            .map_or(u32::MAX, |&k| self.batch[k as usize])
    }

    fn drift_lanes(&self, agents: &[u32], t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        let Some(&a) = agents.first() else {
            return;
        };
        if agents.len() == 1 {
            return self.drift(a as usize, t, x, cache, out);
        }
        // All agents are of one kind: the first one's programs serve them all.
        for (c, &id) in self.ids(&self.drift, a as usize).iter().enumerate() {
            self.set.eval_lanes(id, t, x, cache, out, c);
        }
    }

    fn drift_each(&self, agents: &[u32], t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        // (m >= 1 for every scenario; `max` keeps the chunks well defined regardless.)
        let m = self.m.max(1);
        let stack = Stack::new();
        let states = out.chunks_exact_mut(m).zip(x.chunks_exact(m));
        for ((o, xs), &a) in states.zip(agents) {
            let a = a as usize;
            let ids = self.drift_of.get(a * m..(a + 1) * m).unwrap_or(&[]);
            for (o, &id) in o.iter_mut().zip(ids) {
                *o = self.set.eval_on(&stack, id, t, xs, cache);
            }
        }
    }

    fn pack(&self, agents: &[u32]) -> Option<Packed> {
        let m = self.m;
        let outputs: Vec<(ExprId, u32)> = agents
            .iter()
            .enumerate()
            .flat_map(|(l, &a)| {
                let ids = self.drift_of.get(a as usize * m..(a as usize + 1) * m);
                ids.unwrap_or(&[])
                    .iter()
                    .map(move |&id| (id, (l * m) as u32))
            })
            .collect();
        // (An agent out of range has no ids: no program then.)
        (outputs.len() == agents.len() * m)
            .then(|| self.set.pack(&outputs))
            .flatten()
    }

    #[inline]
    fn disturbance(&self, agent: usize, t: f64, cache: &[f64], out: &mut [f64]) {
        for (o, &id) in out.iter_mut().zip(self.ids(&self.dist, agent)) {
            // Disturbances depend on t only; x is not available to them.
            *o = self.set.eval(id, t, &[], cache);
        }
    }

    #[inline]
    fn is_disturbed(&self, agent: usize) -> bool {
        self.disturbed[self.of[agent] as usize]
    }

    /// `followers[3].dynamics = "log(x - 10)"`; a follower of a table's kind as
    /// `followers.kinds[1].dynamics = ...`; the definitions it uses in parentheses.
    fn describe(&self, agent: usize) -> Option<String> {
        let (_, dynamics, _) = self.sources.get(*self.of.get(agent)? as usize)?;
        self.show(agent, "dynamics", dynamics)
    }

    fn describe_disturbance(&self, agent: usize) -> Option<String> {
        let (_, _, disturbance) = self.sources.get(*self.of.get(agent)? as usize)?;
        self.show(agent, "disturbance", disturbance)
    }
}
