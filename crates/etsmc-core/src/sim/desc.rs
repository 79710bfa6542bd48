//! A scenario as plain data (strings and numbers), the form scenario files and Python
//! dicts take (docs/scenario.md). [`ScenarioDesc::build`] compiles the expressions,
//! builds the graph and the triggers, and validates everything once.

use std::collections::HashMap;
use std::format;
use std::string::{String, ToString};
use std::sync::Arc;
use std::vec;
use std::vec::Vec;

use super::error::SimError;
use super::events::Events;
use super::expr_model::{AgentExprs, ExprModel};
use super::follower_triggers::FollowerTriggers;
use super::graph::{Graph, GraphReport};
use super::path::{FieldPath, Seg};
use super::scenario::{Law, Recording, Scenario, ScenarioSpec};
use crate::rule::{SignalKind, SignalMode, TriggerParams};

/// One trigger table: `rule`, its parameters, and the options every rule takes.
#[derive(Debug, Clone, PartialEq)]
pub struct TriggerDesc {
    /// `sinha2017 | periodic | static | relative | decaying | dynamic`.
    pub rule: String,
    /// The rule's parameters by name (e.g. `("g1", 0.8)`).
    pub params: Vec<(String, f64)>,
    /// `tracking | sigma`.
    pub signal: String,
    /// `level | gap`, or `None` for the rule's default (level; gap for the gap rules).
    pub mode: Option<String>,
    /// Dwell time, `>= 0`.
    pub min_interval: f64,
    /// Heartbeat, `>= 0` or `inf`.
    pub max_interval: f64,
    /// For a follower's or kind's own trigger without `rule`, which follows the
    /// scenario's `[trigger]` (docs/scenario.md, "A follower's own trigger"): the keys it
    /// wrote itself, in their order (the other fields are the scenario's, as read).
    /// `None` for a trigger with its `rule` (and for the scenario's `[trigger]`).
    pub own: Option<Vec<String>>,
}

/// One agent's table (`[leader]` or one `[[followers]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentDesc {
    /// Drift (leader: nominal velocity), one expression per component.
    pub dynamics: Vec<String>,
    /// Initial state, m values.
    pub x0: Vec<f64>,
    /// Formation offset, m values (ignored for the leader).
    pub offset: Vec<f64>,
    /// Disturbance, one expression per component.
    pub disturbance: Vec<String>,
    /// A per-follower trigger replacing the scenario's (or, without `rule`, changing
    /// some of its keys: [`TriggerDesc::own`]).
    pub trigger: Option<TriggerDesc>,
}

/// What the followers of one kind share: their dynamics, disturbance and trigger.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerKind {
    /// Drift, one expression per component.
    pub dynamics: Vec<String>,
    /// Disturbance, one expression per component.
    pub disturbance: Vec<String>,
    /// A trigger replacing the scenario's for the followers of this kind (or, without
    /// `rule`, changing some of its keys: [`TriggerDesc::own`]).
    pub trigger: Option<TriggerDesc>,
}

/// The followers as columns, for large swarms: a few kinds, the kind of each follower,
/// and their initial states and offsets (O(N) numbers, no per-follower strings).
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerTable {
    /// The kinds, numbered from 0.
    pub kinds: Vec<FollowerKind>,
    /// The kind of followers 1..N (N values).
    pub kind: Vec<u32>,
    /// Initial states, N m values row-major (follower i's at `(i - 1) m..i m`).
    pub x0: Vec<f64>,
    /// Formation offsets, N m values row-major.
    pub offset: Vec<f64>,
}

/// A whole scenario as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioDesc {
    /// State dimension.
    pub m: usize,
    /// Final time.
    pub t_end: f64,
    /// Step.
    pub dt: f64,
    /// What to keep.
    pub recording: Recording,
    /// Tolerance of the settling time.
    pub settle_tol: f64,
    /// Sampled or located events, with a located run's options.
    pub events: Events,
    /// Named sub-expressions.
    pub definitions: Vec<(String, String)>,
    /// The leader.
    pub leader: AgentDesc,
    /// The followers, in index order 1..N (empty when `follower_table` is given).
    pub followers: Vec<AgentDesc>,
    /// Or the followers as a table (then `followers` must be empty).
    pub follower_table: Option<FollowerTable>,
    /// Dense N x N adjacency among followers, row-major, or
    pub adjacency: Option<Vec<f64>>,
    /// an edge list `(i, j, a_ij)` with followers numbered 1..N.
    pub edges: Option<Vec<(usize, usize, f64)>>,
    /// Pinning gains, N values.
    pub pinning: Vec<f64>,
    /// `paper | cancel | local`.
    pub law: String,
    /// Gain `K`.
    pub k: f64,
    /// Exponent `tau`.
    pub tau: f64,
    /// The trigger of every follower without its own.
    pub trigger: TriggerDesc,
}

/// The parameters each rule takes (and their defaults, `None` = required).
pub fn rule_parameters(rule: &str) -> Option<&'static [(&'static str, Option<f64>)]> {
    Some(match rule {
        "sinha2017" => &[
            ("g1", None),
            ("g2", None),
            ("c0", None),
            ("c1", None),
            ("beta", None),
        ],
        "periodic" => &[("h", None)],
        "static" => &[("c0", None)],
        "relative" => &[("delta", None), ("c0", None)],
        "decaying" => &[("c0", None), ("c1", None), ("beta", None)],
        "dynamic" => &[
            ("delta", None),
            ("lambda", None),
            ("theta", None),
            ("eta0", Some(0.0)),
        ],
        _ => return None,
    })
}

/// The rule names.
pub const RULES: [&str; 6] = [
    "sinha2017",
    "periodic",
    "static",
    "relative",
    "decaying",
    "dynamic",
];

impl TriggerDesc {
    /// Builds validated trigger parameters; errors are reported under `path`.
    pub fn build(&self, path: &FieldPath) -> Result<TriggerParams<f64>, SimError> {
        let Some(names) = rule_parameters(&self.rule) else {
            return Err(SimError::config(
                path.key("rule"),
                format!("unknown rule {:?}; expected one of {RULES:?}", self.rule),
            ));
        };
        for (k, _) in &self.params {
            if !names.iter().any(|(n, _)| n == k) {
                let allowed: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
                return Err(SimError::config(
                    path.key(k),
                    format!(
                        "rule {} does not take parameter {k:?}; it takes {allowed:?}",
                        self.rule
                    ),
                ));
            }
        }
        let mut vals = [0.0f64; 5];
        for (slot, (name, default)) in names.iter().enumerate() {
            let given = self.params.iter().find(|(k, _)| k == name).map(|p| p.1);
            vals[slot] = match (given, default) {
                (Some(v), _) => v,
                (None, Some(d)) => *d,
                (None, None) => {
                    return Err(SimError::config(
                        path.key(name),
                        format!("rule {} requires parameter {name}", self.rule),
                    ));
                }
            };
        }
        let v = vals;
        let base = match self.rule.as_str() {
            "sinha2017" => TriggerParams::sinha2017(v[0], v[1], v[2], v[3], v[4]),
            "periodic" => TriggerParams::periodic(v[0]),
            "static" => TriggerParams::static_threshold(v[0]),
            "relative" => TriggerParams::relative(v[0], v[1]),
            "decaying" => TriggerParams::decaying(v[0], v[1], v[2]),
            _ => TriggerParams::dynamic(v[0], v[1], v[2], v[3]),
        }
        .map_err(|e| SimError::at(path, e))?;
        let signal = match self.signal.as_str() {
            "tracking" => SignalKind::Tracking,
            "sigma" => SignalKind::Sigma,
            other => {
                return Err(SimError::config(
                    path.key("signal"),
                    format!("unknown signal {other:?}; expected \"tracking\" or \"sigma\""),
                ));
            }
        };
        let mode = match self.mode.as_deref() {
            None => base.mode(),
            Some("level") => SignalMode::Level,
            Some("gap") => SignalMode::Gap,
            Some(other) => {
                return Err(SimError::config(
                    path.key("mode"),
                    format!("unknown mode {other:?}; expected \"level\" or \"gap\""),
                ));
            }
        };
        base.with_signal(signal, mode)
            .and_then(|p| p.with_max_interval(self.max_interval))
            .and_then(|p| p.with_min_interval(self.min_interval))
            .map_err(|e| SimError::at(path, e))
    }
}

/// `v`, at `field`, has m values.
pub(crate) fn check_len<T>(field: FieldPath, v: &[T], m: usize) -> Result<(), SimError> {
    if v.len() == m {
        Ok(())
    } else {
        Err(SimError::config(
            field,
            format!("needs m = {m} values, got {}", v.len()),
        ))
    }
}

fn check_finite(field: &FieldPath, v: &[f64]) -> Result<(), SimError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(c) => Err(SimError::config(
            if v.len() == 1 {
                field.clone()
            } else {
                field.index(c)
            },
            format!("must be finite, got {}", v[c]),
        )),
    }
}

impl ScenarioDesc {
    /// The graph alone (shapes and weights validated, reachability not required).
    pub fn graph(&self) -> Result<Graph, SimError> {
        Graph::from_links(
            self.n(),
            self.adjacency.as_deref(),
            self.edges.as_deref(),
            &self.pinning,
        )
    }

    /// The graph report (README, Semantics). Unlike [`ScenarioDesc::build`] it reports an
    /// unreachable graph instead of failing; every other error still fails.
    pub fn check(&self) -> Result<GraphReport, SimError> {
        match self.build() {
            Ok(sc) => Ok(sc.report()),
            Err(SimError::Unreachable { .. }) => {
                let table = self.follower_table.iter().flat_map(|t| &t.kinds);
                let beta = core::iter::once(&self.trigger)
                    .chain(self.followers.iter().filter_map(|f| f.trigger.as_ref()))
                    .chain(table.filter_map(|k| k.trigger.as_ref()))
                    .find(|t| t.rule == "sinha2017")
                    .and_then(|t| t.params.iter().find(|p| p.0 == "beta").map(|p| p.1));
                Ok(self.graph()?.report(beta))
            }
            Err(e) => Err(e),
        }
    }

    /// Whether `other` compiles to the same model as `self`: the same state dimension,
    /// definitions, and dynamics and disturbances of every agent (so the same agent
    /// kinds). Runs that differ only in numbers outside their expressions (gains,
    /// triggers, initial states, offsets, graph, `t_end`) have the same model, and a
    /// sweep steps them together as lanes of one program.
    pub fn same_model(&self, other: &ScenarioDesc) -> bool {
        fn sources(a: &AgentDesc) -> (&[String], &[String]) {
            (&a.dynamics, &a.disturbance)
        }
        fn kinds(t: &FollowerTable) -> impl Iterator<Item = (&[String], &[String])> {
            t.kinds
                .iter()
                .map(|k| (&k.dynamics[..], &k.disturbance[..]))
        }
        let tables = match (&self.follower_table, &other.follower_table) {
            (None, None) => true,
            (Some(a), Some(b)) => a.kind == b.kind && kinds(a).eq(kinds(b)),
            _ => false,
        };
        self.m == other.m
            && self.definitions == other.definitions
            && sources(&self.leader) == sources(&other.leader)
            && self.followers.len() == other.followers.len()
            && self
                .followers
                .iter()
                .zip(&other.followers)
                .all(|(a, b)| sources(a) == sources(b))
            && tables
    }

    /// Number of followers N.
    pub fn n(&self) -> usize {
        match &self.follower_table {
            Some(t) => t.kind.len(),
            None => self.followers.len(),
        }
    }

    /// Compiles and validates the whole scenario.
    pub fn build(&self) -> Result<Scenario, SimError> {
        let m = self.m;
        let n = self.n();
        if m == 0 {
            return Err(SimError::config("m", "state dimension must be >= 1, got 0"));
        }
        if self.follower_table.is_some() && !self.followers.is_empty() {
            return Err(SimError::config(
                "followers",
                "give the followers as a list or as a table, not both",
            ));
        }
        if n == 0 {
            return Err(SimError::config(
                "followers",
                "at least one follower is required",
            ));
        }
        let law = match self.law.as_str() {
            "paper" => Law::Paper,
            "cancel" => Law::Cancel,
            "local" => Law::Local,
            other => {
                return Err(SimError::config(
                    "controller.law",
                    format!("unknown law {other:?}; expected \"paper\", \"cancel\" or \"local\""),
                ));
            }
        };
        let global = self.trigger.build(&FieldPath::root().key("trigger"))?;
        let leader = &self.leader;
        let lp = FieldPath::root().key("leader");
        check_agent(&lp, &leader.dynamics, &leader.disturbance, m)?;
        check_len(lp.key("x0"), &leader.x0, m)?;
        check_finite(&lp.key("x0"), &leader.x0)?;
        let mut x0 = Vec::with_capacity((n + 1) * m);
        x0.extend_from_slice(&leader.x0);
        let mut exprs = vec![AgentExprs {
            path: lp.to_string(),
            dynamics: leader.dynamics.clone(),
            disturbance: leader.disturbance.clone(),
        }];
        let FollowerColumns {
            offsets,
            triggers,
            of,
        } = match &self.follower_table {
            None => self.list_followers(global, &mut x0, &mut exprs)?,
            Some(table) => table.columns(m, global, &mut x0, &mut exprs)?,
        };
        let graph = self.graph()?;
        let model = ExprModel::new(m, &self.definitions, &exprs, of)?;
        Scenario::new(ScenarioSpec {
            m,
            t_end: self.t_end,
            dt: self.dt,
            recording: self.recording,
            settle_tol: self.settle_tol,
            graph,
            law,
            k: self.k,
            tau: self.tau,
            triggers,
            x0,
            offsets,
            model: Arc::new(model),
        })
        .map_err(|e| self.at_trigger_origin(e))?
        .with_events(self.events)
    }

    /// An error the scenario names at follower i's trigger (`followers[i].trigger...`,
    /// the check of a trigger against the follower's place in the graph), named where
    /// the key at fault was given: the follower's or its kind's own trigger if that
    /// trigger wrote it, else the scenario's `[trigger]` (a follower without a trigger
    /// of its own, or one whose trigger without `rule` left that key to `[trigger]`);
    /// with the follower's number in the message unless it is named in the path.
    fn at_trigger_origin(&self, e: SimError) -> SimError {
        let SimError::Config { field, message } = &e else {
            return e;
        };
        let [Seg::Key(f), Seg::Index(i), Seg::Key(t), rest @ ..] = field.segments() else {
            return e;
        };
        if f != "followers" || t != "trigger" || *i == 0 {
            return e;
        }
        // Whether `own` (a follower's or kind's trigger) wrote the key at fault.
        let wrote = |own: &TriggerDesc| match (&own.own, rest.first()) {
            (Some(keys), Some(Seg::Key(k))) => keys.contains(k),
            _ => true,
        };
        let scenario = FieldPath::root().key("trigger");
        let origin = match &self.follower_table {
            None => match self.followers.get(i - 1) {
                Some(ag) => match &ag.trigger {
                    Some(own) if wrote(own) => return e,
                    _ => scenario,
                },
                None => return e,
            },
            Some(table) => match table
                .kind
                .get(i - 1)
                .map(|&q| (q, &table.kinds[q as usize]))
            {
                Some((q, kind)) if kind.trigger.as_ref().is_some_and(wrote) => FieldPath::root()
                    .key("followers")
                    .key("kinds")
                    .index(q as usize)
                    .key("trigger"),
                Some(_) => scenario,
                None => return e,
            },
        };
        let mut field = origin;
        for seg in rest {
            field = match seg {
                Seg::Key(k) => field.key(k),
                Seg::Index(c) => field.index(*c),
            };
        }
        SimError::config(field, format!("follower {i}: {message}"))
    }

    /// The list of followers, checked: offsets, triggers and the expression kind of each
    /// agent (followers with the same dynamics and disturbance share one, named by the
    /// first of them; the leader's is 0); states and expressions appended.
    fn list_followers(
        &self,
        global: TriggerParams<f64>,
        x0: &mut Vec<f64>,
        exprs: &mut Vec<AgentExprs>,
    ) -> Result<FollowerColumns, SimError> {
        let m = self.m;
        let n = self.followers.len();
        let mut offsets = Vec::with_capacity(n * m);
        let mut triggers = Vec::with_capacity(n);
        let all = FieldPath::root().key("followers");
        for (k, ag) in self.followers.iter().enumerate() {
            let path = all.index(k + 1);
            check_agent(&path, &ag.dynamics, &ag.disturbance, m)?;
            check_len(path.key("x0"), &ag.x0, m)?;
            check_finite(&path.key("x0"), &ag.x0)?;
            x0.extend_from_slice(&ag.x0);
            check_len(path.key("offset"), &ag.offset, m)?;
            check_finite(&path.key("offset"), &ag.offset)?;
            offsets.extend_from_slice(&ag.offset);
            triggers.push(match &ag.trigger {
                Some(t) => t.build(&path.key("trigger"))?,
                None => global,
            });
        }
        let (first, of) = kinds_of(&self.followers);
        for k in first {
            let ag = &self.followers[k];
            exprs.push(AgentExprs {
                path: all.index(k + 1).to_string(),
                dynamics: ag.dynamics.clone(),
                disturbance: ag.disturbance.clone(),
            });
        }
        Ok(FollowerColumns {
            offsets,
            triggers: triggers.into(),
            of,
        })
    }
}

/// What the followers add to a scenario beside their initial states.
struct FollowerColumns {
    /// Formation offsets, N m values.
    offsets: Vec<f64>,
    /// The trigger of each follower.
    triggers: FollowerTriggers,
    /// The expression kind of each agent (the leader's first).
    of: Vec<u32>,
}

impl FollowerTable {
    /// The columns of a table of `kinds` kinds and state dimension m: at least one kind,
    /// N m values in `x0` and in `offset` (N = the length of `kind`), finite, and kind
    /// numbers below `kinds`.
    pub fn check_columns(
        kinds: usize,
        m: usize,
        kind: &[u32],
        x0: &[f64],
        offset: &[f64],
    ) -> Result<(), SimError> {
        let n = kind.len();
        let all = FieldPath::root().key("followers");
        if kinds == 0 {
            return Err(SimError::config(
                all.key("kinds"),
                "at least one kind is required",
            ));
        }
        for (name, col) in [("x0", x0), ("offset", offset)] {
            Self::check_length(name, col, n, m)?;
            if let Some(q) = col.iter().position(|v| !v.is_finite()) {
                let (i, c) = (q / m + 1, q % m);
                let field = if m == 1 {
                    all.index(i).key(name)
                } else {
                    all.index(i).key(name).index(c)
                };
                return Err(SimError::config(
                    field,
                    format!("must be finite, got {}", col[q]),
                ));
            }
        }
        if let Some(i) = kind.iter().position(|&k| k as usize >= kinds) {
            return Err(Self::no_kind(i + 1, kind[i], kinds));
        }
        Ok(())
    }

    /// The column `name` (`x0` or `offset`) of a table of `n` followers of dimension
    /// `m` has N m values.
    pub fn check_length(name: &str, col: &[f64], n: usize, m: usize) -> Result<(), SimError> {
        if col.len() == n * m {
            return Ok(());
        }
        Err(SimError::config(
            FieldPath::root().key("followers").key(name),
            format!(
                "needs N m = {} values (N = {n} followers, m = {m}), got {}",
                n * m,
                col.len()
            ),
        ))
    }

    /// Follower `i` (1..N) is of kind `k`, which a table of `kinds` kinds does not have.
    pub fn no_kind(i: usize, k: u32, kinds: usize) -> SimError {
        let range = match kinds {
            0 => String::from("none"),
            _ => format!("0..{}", kinds - 1),
        };
        SimError::config(
            FieldPath::root().key("followers").index(i).key("kind"),
            format!("kind {k} does not exist: there are {kinds} kinds ({range})"),
        )
    }

    /// The table, checked (its kinds, column lengths, finite values, kind numbers), as
    /// `ScenarioDesc::list_followers` does for a list; the kinds' expressions are appended
    /// once each.
    fn columns(
        &self,
        m: usize,
        global: TriggerParams<f64>,
        x0: &mut Vec<f64>,
        exprs: &mut Vec<AgentExprs>,
    ) -> Result<FollowerColumns, SimError> {
        let all = FieldPath::root().key("followers");
        let mut kind_triggers = Vec::with_capacity(self.kinds.len());
        for (q, kind) in self.kinds.iter().enumerate() {
            let path = all.key("kinds").index(q);
            check_agent(&path, &kind.dynamics, &kind.disturbance, m)?;
            kind_triggers.push(match &kind.trigger {
                Some(t) => t.build(&path.key("trigger"))?,
                None => global,
            });
            exprs.push(AgentExprs {
                path: path.to_string(),
                dynamics: kind.dynamics.clone(),
                disturbance: kind.disturbance.clone(),
            });
        }
        Self::check_columns(self.kinds.len(), m, &self.kind, &self.x0, &self.offset)?;
        x0.extend_from_slice(&self.x0);
        // `check_columns` refused kind numbers of `kinds` or more, so this never fails.
        let triggers = FollowerTriggers::by_kind(&kind_triggers, &self.kind).ok_or_else(|| {
            SimError::config(
                all.key("kind"),
                format!("a kind number of {} or more", self.kinds.len()),
            )
        })?;
        let of = core::iter::once(0)
            .chain(self.kind.iter().map(|&k| k + 1))
            .collect();
        Ok(FollowerColumns {
            offsets: self.offset.clone(),
            triggers,
            of,
        })
    }
}

/// The expression lists of one agent or kind have m entries each.
fn check_agent(
    path: &FieldPath,
    dynamics: &[String],
    disturbance: &[String],
    m: usize,
) -> Result<(), SimError> {
    check_len(path.key("dynamics"), dynamics, m)?;
    check_len(path.key("disturbance"), disturbance, m)
}

/// Groups a list of followers into kinds: followers with the same dynamics and
/// disturbance share one kind of compiled expressions (`of[a]` for agent `a`, the
/// leader's kind 0). The first follower of a kind names its fields in errors.
pub(crate) fn kinds_of(followers: &[AgentDesc]) -> (Vec<usize>, Vec<u32>) {
    let mut first: Vec<usize> = Vec::new();
    let mut seen: HashMap<(&[String], &[String]), u32> = HashMap::new();
    let mut of = Vec::with_capacity(followers.len() + 1);
    of.push(0);
    for (i, f) in followers.iter().enumerate() {
        let next = first.len() as u32 + 1;
        let kind = *seen
            .entry((f.dynamics.as_slice(), f.disturbance.as_slice()))
            .or_insert_with(|| {
                first.push(i);
                next
            });
        of.push(kind);
    }
    (first, of)
}
