//! A [`Model`] whose drifts and disturbances are compiled expressions (SPEC section 8).
//! Time-only sub-expressions (e.g. `cos(2*pi*t)`) are computed once per stage for all
//! agents through the shared slot table of [`ExprSet`].

use std::collections::HashMap;
use std::string::String;
use std::vec::Vec;

use super::model::Model;
use crate::expr::{ExprError, ExprId, ExprSet};

/// Sources of one agent's expressions, one string per state component.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentExprs {
    /// Field path prefix for errors, e.g. `followers[2]` or `leader`.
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
    drift: Vec<ExprId>,
    dist: Vec<ExprId>,
    disturbed: Vec<bool>,
    /// Kind of each agent: agents with the same drift programs share one.
    kinds: Vec<u32>,
}

impl ExprModel {
    /// Compiles every expression once. `agents[0]` is the leader.
    pub fn new(
        m: usize,
        definitions: &[(String, String)],
        agents: &[AgentExprs],
    ) -> Result<ExprModel, ExprError> {
        let mut set = ExprSet::new(m, definitions)?;
        let mut drift = Vec::with_capacity(agents.len() * m);
        let mut dist = Vec::with_capacity(agents.len() * m);
        let mut disturbed = Vec::with_capacity(agents.len());
        // Agents of the same kind share one compiled program: each distinct source is
        // compiled once (errors name the first field that uses it).
        let mut compiled: HashMap<&str, ExprId> = HashMap::new();
        let mut time_only: HashMap<&str, ExprId> = HashMap::new();
        for a in agents {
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
        let mut kind_of: HashMap<&[ExprId], u32> = HashMap::new();
        let kinds = drift
            .chunks(m.max(1))
            .map(|ids| {
                let next = kind_of.len() as u32;
                *kind_of.entry(ids).or_insert(next)
            })
            .collect();
        Ok(ExprModel {
            set,
            m,
            drift,
            dist,
            disturbed,
            kinds,
        })
    }
}

impl Model for ExprModel {
    fn agents(&self) -> usize {
        self.disturbed.len()
    }

    fn cache_len(&self) -> usize {
        self.set.time_slots()
    }

    #[inline]
    fn prepare(&self, t: f64, cache: &mut [f64]) {
        self.set.prepare(t, cache);
    }

    #[inline]
    fn drift(&self, agent: usize, t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        if self.m == 1 {
            out[0] = self.set.eval(self.drift[agent], t, x, cache);
            return;
        }
        let ids = &self.drift[agent * self.m..(agent + 1) * self.m];
        for (o, &id) in out.iter_mut().zip(ids) {
            *o = self.set.eval(id, t, x, cache);
        }
    }

    fn kind(&self, agent: usize) -> u32 {
        self.kinds.get(agent).copied().unwrap_or(u32::MAX)
    }

    fn drift_lanes(&self, agents: &[u32], t: f64, x: &[f64], cache: &[f64], out: &mut [f64]) {
        let Some(&a) = agents.first() else {
            return;
        };
        if agents.len() == 1 {
            return self.drift(a as usize, t, x, cache, out);
        }
        // All agents are of one kind: the first one's programs serve them all.
        let ids = &self.drift[a as usize * self.m..(a as usize + 1) * self.m];
        for (c, &id) in ids.iter().enumerate() {
            self.set.eval_lanes(id, t, x, cache, out, c);
        }
    }

    #[inline]
    fn disturbance(&self, agent: usize, t: f64, cache: &[f64], out: &mut [f64]) {
        if self.m == 1 {
            out[0] = self.set.eval(self.dist[agent], t, &[], cache);
            return;
        }
        let ids = &self.dist[agent * self.m..(agent + 1) * self.m];
        for (o, &id) in out.iter_mut().zip(ids) {
            // Disturbances depend on t only; x is not available to them.
            *o = self.set.eval(id, t, &[], cache);
        }
    }

    #[inline]
    fn is_disturbed(&self, agent: usize) -> bool {
        self.disturbed[agent]
    }
}
