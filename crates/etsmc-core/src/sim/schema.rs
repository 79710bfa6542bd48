//! The scenario format (docs/scenario.md), read once: a [`Value`] tree (a parsed TOML
//! file or a Python dict) becomes a [`ScenarioDesc`]. This is the only place that knows
//! the keys, their defaults, their types and the messages about them; value ranges are
//! checked where the values are built ([`ScenarioDesc::build`]).
//!
//! Overrides (sweeps, `with_overrides`) are applied to the tree ([`apply_override`])
//! and the tree is read again; nothing else converts a scenario.

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use super::desc::{AgentDesc, FollowerKind, FollowerTable, ScenarioDesc, TriggerDesc};
use super::dopri::Method;
use super::error::SimError;
use super::events::{Events, Located, OnZeno};
use super::path::{FieldPath, Seg};
use super::scenario::Recording;
use super::value::{Value, quoted, quoted_list};

/// The tables of a scenario.
pub const SECTIONS: &[&str] = &[
    "simulation",
    "definitions",
    "graph",
    "leader",
    "followers",
    "controller",
    "trigger",
];
/// `[simulation]`: the keys every run takes, then [`LOCATED_KEYS`].
pub const SIMULATION_KEYS: &[&str] = &[
    "t_end",
    "dt",
    "record_every",
    "record",
    "settle_tol",
    "events",
    "method",
    "rtol",
    "atol",
    "event_tol",
    "zeno_count",
    "zeno_tol",
    "on_zeno",
    "zeno_dwell",
];
/// The `[simulation]` keys that only a located run takes: those after `method`.
pub const LOCATED_KEYS: &[&str] = SIMULATION_KEYS.split_at(EVERY_RUN).1;
/// How many of [`SIMULATION_KEYS`] every run takes.
const EVERY_RUN: usize = 7;
/// `[graph]`.
pub const GRAPH_KEYS: &[&str] = &["adjacency", "edges", "pinning"];
/// `[leader]`.
pub const LEADER_KEYS: &[&str] = &["dynamics", "x0", "disturbance"];
/// One `[[followers]]` table.
pub const FOLLOWER_KEYS: &[&str] = &["dynamics", "x0", "offset", "disturbance", "trigger"];
/// The followers as a table of columns.
pub const TABLE_KEYS: &[&str] = &["kinds", "kind", "x0", "offset"];
/// One kind of a follower table.
pub const KIND_KEYS: &[&str] = &["dynamics", "disturbance", "trigger"];
/// `[controller]`.
pub const CONTROLLER_KEYS: &[&str] = &["law", "K", "tau"];
/// The options every trigger rule takes (its parameters are the other keys).
pub const TRIGGER_OPTIONS: &[&str] = &["signal", "mode", "min_interval", "max_interval"];
/// Edge columns.
pub const EDGE_COLUMNS: &[&str] = &["i", "j", "w"];

/// The defaults of `[simulation]`.
pub const DEFAULT_RECORD_EVERY: usize = 1;
/// The default of `simulation.record`.
pub const DEFAULT_RECORD: &str = "full";
/// The default of `simulation.settle_tol`.
pub const DEFAULT_SETTLE_TOL: f64 = 1e-2;
/// The default of a trigger's `signal`.
pub const DEFAULT_SIGNAL: &str = "tracking";

/// Short names of the `[simulation]` keys accepted by [`apply_override`] (`dt` for
/// `simulation.dt`), and the sections by their names.
fn canonical_override(path: FieldPath) -> FieldPath {
    match path.segments() {
        [Seg::Key(k), ..] if SIMULATION_KEYS.contains(&k.as_str()) => {
            FieldPath::root().key("simulation").join(&path)
        }
        _ => path,
    }
}

fn err(path: &FieldPath, message: impl Into<String>) -> SimError {
    SimError::config(path, message)
}

fn wrong(path: &FieldPath, expected: &str, v: &Value) -> SimError {
    err(path, format!("expected {expected}, got {}", v.describe()))
}

/// A table of the format, its unknown keys refused when it is opened.
struct Table<'a> {
    entries: &'a [(String, Value)],
    path: FieldPath,
}

impl<'a> Table<'a> {
    fn open(
        v: &'a Value,
        path: FieldPath,
        label: &str,
        allowed: &[&str],
    ) -> Result<Self, SimError> {
        let Value::Table(entries) = v else {
            return Err(err(
                &path,
                format!("{label} must be a table, got {}", v.describe()),
            ));
        };
        for (key, _) in entries {
            if !allowed.contains(&key.as_str()) {
                return Err(err(
                    &path.key(key),
                    format!(
                        "unknown key {} in {label}; expected one of {}",
                        quoted(key),
                        quoted_list(allowed)
                    ),
                ));
            }
        }
        Ok(Table { entries, path })
    }

    fn at(&self, key: &str) -> FieldPath {
        self.path.key(key)
    }

    /// The value of `key`; `None` when it is missing or `None`.
    fn opt(&self, key: &str) -> Option<&'a Value> {
        self.get(key).filter(|v| !matches!(v, Value::Null))
    }

    fn get(&self, key: &str) -> Option<&'a Value> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The value of a required `key` (a `None` is handed on, for its reader to refuse).
    fn req(&self, key: &str, label: &str) -> Result<&'a Value, SimError> {
        self.get(key).ok_or_else(|| {
            err(
                &self.at(key),
                format!("missing key {} in {label}", quoted(key)),
            )
        })
    }
}

/// A real number: an integer or a float, not a bool.
fn number(path: &FieldPath, v: &Value) -> Result<f64, SimError> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Int(i) => Ok(*i as f64),
        Value::BigInt(_) => Err(err(
            path,
            format!(
                "{} is out of range (a number needs at most 308 digits, and a finite one is what every field takes)",
                v.describe()
            ),
        )),
        _ => Err(wrong(path, "a number", v)),
    }
}

/// A non-negative integer (not a bool, not a float).
fn count(path: &FieldPath, v: &Value) -> Result<usize, SimError> {
    match v {
        Value::Int(i) if *i >= 0 => Ok(*i as usize),
        Value::Int(i) => Err(err(path, format!("must be >= 0, got {i}"))),
        Value::BigInt(_) => Err(err(
            path,
            format!("{} is out of range (at most 2^63 - 1)", v.describe()),
        )),
        _ => Err(wrong(path, "an integer", v)),
    }
}

/// A follower or edge number: an integer, or a float with an integer value (edge
/// columns given as float arrays).
fn index(path: &FieldPath, v: &Value) -> Result<usize, SimError> {
    match v {
        Value::Float(x) if x.fract() == 0.0 && *x >= 0.0 && *x < 2f64.powi(53) => Ok(*x as usize),
        Value::Float(_) => Err(wrong(path, "an integer", v)),
        _ => count(path, v),
    }
}

fn string(path: &FieldPath, v: &Value) -> Result<String, SimError> {
    match v {
        Value::Str(s) => Ok(s.clone()),
        _ => Err(wrong(path, "a string", v)),
    }
}

/// An entry of the lists that a column holds as it is: a number (a float column) or a
/// follower or edge number (an index column).
trait Entry: Copy {
    /// What a list of them is, in messages.
    const LIST: &'static str;
    /// The column of them, when `v` is one.
    fn column(v: &Value) -> Option<&[Self]>;
    /// One entry.
    fn read(path: &FieldPath, v: &Value) -> Result<Self, SimError>;
}

/// `impl Entry` for a type: its column variant of [`Value`], what a list of them is,
/// and the reader of one.
macro_rules! entry {
    ($t:ty, $column:ident, $list:literal, $read:expr) => {
        impl Entry for $t {
            const LIST: &'static str = $list;
            fn column(v: &Value) -> Option<&[$t]> {
                match v {
                    Value::$column(c) => Some(c),
                    _ => None,
                }
            }
            fn read(path: &FieldPath, v: &Value) -> Result<$t, SimError> {
                ($read)(path, v)
            }
        }
    };
}

entry!(f64, Floats, "a list of numbers", number);
entry!(u32, Indices, "a list of integers", |p: &FieldPath, v| {
    to_u32(p, index(p, v)?)
});

/// A list of entries: its column as it is, or each entry of a list (or of the other
/// column type) read; entry k is named `name(k)` in errors.
fn list<T: Entry>(
    path: &FieldPath,
    v: &Value,
    name: impl Fn(usize) -> FieldPath,
) -> Result<Vec<T>, SimError> {
    if let Some(c) = T::column(v) {
        return Ok(c.to_vec());
    }
    match v {
        Value::List(items) => items
            .iter()
            .enumerate()
            .map(|(k, x)| T::read(&name(k), x))
            .collect(),
        Value::Floats(c) => c
            .iter()
            .enumerate()
            .map(|(k, &x)| T::read(&name(k), &Value::Float(x)))
            .collect(),
        Value::Indices(c) => c
            .iter()
            .enumerate()
            .map(|(k, &i)| T::read(&name(k), &Value::Int(i64::from(i))))
            .collect(),
        _ => Err(wrong(path, T::LIST, v)),
    }
}

fn to_u32(path: &FieldPath, i: usize) -> Result<u32, SimError> {
    u32::try_from(i).map_err(|_| err(path, format!("must be below 2^32, got {i}")))
}

/// A number (m = 1) or a list of m numbers; `broadcast`: a number stands for all m.
fn vector(path: &FieldPath, v: &Value, m: usize, broadcast: bool) -> Result<Vec<f64>, SimError> {
    if let Value::Int(_) | Value::Float(_) | Value::BigInt(_) = v {
        let x = number(path, v)?;
        return Ok(vec![x; if broadcast { m } else { 1 }]);
    }
    let out = list::<f64>(path, v, |k| path.index(k))?;
    if out.is_empty() {
        return Err(err(path, "needs at least one value, got an empty list"));
    }
    Ok(out)
}

/// One expression (m = 1; with `broadcast` one for all m) or a list of m.
fn expressions(
    path: &FieldPath,
    v: &Value,
    m: usize,
    broadcast: bool,
) -> Result<Vec<String>, SimError> {
    let out = match v {
        Value::Str(s) if m == 1 || broadcast => vec![s.clone(); m],
        Value::Str(_) => {
            return Err(err(
                path,
                format!("m = {m}: expected a list of {m} expressions, got one string"),
            ));
        }
        Value::List(items) => items
            .iter()
            .enumerate()
            .map(|(k, x)| string(&path.index(k), x))
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err(wrong(path, "an expression (a string) or a list of them", v)),
    };
    if out.len() != m {
        return Err(err(
            path,
            format!("needs m = {m} expressions, got {}", out.len()),
        ));
    }
    Ok(out)
}

/// The state dimension: the length of the leader's `x0`.
fn dimension(path: &FieldPath, leader: &Table<'_>) -> Result<usize, SimError> {
    let x0 = leader.req("x0", "[leader]")?;
    Ok(vector(&path.key("x0"), x0, 1, false)?.len())
}

/// Reads a whole scenario.
pub fn read(v: &Value) -> Result<ScenarioDesc, SimError> {
    let root = FieldPath::root();
    let top = Table::open(v, root.clone(), "the scenario", SECTIONS)?;
    let section = |name: &str| {
        top.get(name).ok_or_else(|| {
            err(
                &root.key(name),
                format!(
                    "missing key {} in the scenario: the table [{name}] is required",
                    quoted(name)
                ),
            )
        })
    };
    let sim = Table::open(
        section("simulation")?,
        root.key("simulation"),
        "[simulation]",
        SIMULATION_KEYS,
    )?;
    let t_end = number(&sim.at("t_end"), sim.req("t_end", "[simulation]")?)?;
    let dt = number(&sim.at("dt"), sim.req("dt", "[simulation]")?)?;
    let every = match sim.opt("record_every") {
        Some(v) => count(&sim.at("record_every"), v)?,
        None => DEFAULT_RECORD_EVERY,
    };
    let record = match sim.opt("record") {
        Some(v) => string(&sim.at("record"), v)?,
        None => String::from(DEFAULT_RECORD),
    };
    let (trajectory, events) = match record.as_str() {
        "full" => (true, true),
        "events" => (false, true),
        "summary" => (false, false),
        other => {
            return Err(err(
                &sim.at("record"),
                format!("unknown record {other:?}; expected \"full\", \"events\" or \"summary\""),
            ));
        }
    };
    let settle_tol = match sim.opt("settle_tol") {
        Some(v) => number(&sim.at("settle_tol"), v)?,
        None => DEFAULT_SETTLE_TOL,
    };
    let event_mode = read_events(&sim, dt)?;
    let definitions = match top.opt("definitions") {
        Some(v) => definitions(v)?,
        None => Vec::new(),
    };
    let leader_path = root.key("leader");
    let leader_t = Table::open(
        section("leader")?,
        leader_path.clone(),
        "[leader]",
        LEADER_KEYS,
    )?;
    let m = dimension(&leader_path, &leader_t)?;
    let leader = AgentDesc {
        dynamics: expressions(
            &leader_t.at("dynamics"),
            leader_t.req("dynamics", "[leader]")?,
            m,
            false,
        )?,
        x0: vector(
            &leader_t.at("x0"),
            leader_t.req("x0", "[leader]")?,
            m,
            false,
        )?,
        offset: vec![0.0; m],
        disturbance: disturbance(&leader_t, m)?,
        trigger: None,
    };
    let trigger_v = section("trigger")?;
    let trigger = trigger(trigger_v, root.key("trigger"), None)?;
    let followers_v = section("followers")?;
    let (followers, follower_table) = match followers_v {
        Value::Table(_) if followers_v.get("kinds").is_some() => {
            (Vec::new(), Some(follower_table(followers_v, m, trigger_v)?))
        }
        _ => (follower_list(followers_v, m, trigger_v)?, None),
    };
    let graph = Table::open(section("graph")?, root.key("graph"), "[graph]", GRAPH_KEYS)?;
    let pinning_path = graph.at("pinning");
    let pinning = list::<f64>(&pinning_path, graph.req("pinning", "[graph]")?, |k| {
        pinning_path.index(k)
    })?;
    let (adjacency, edges) = match (graph.opt("adjacency"), graph.opt("edges")) {
        (Some(_), Some(_)) => {
            return Err(err(&graph.path, "give either adjacency or edges, not both"));
        }
        (Some(a), None) => (Some(adjacency(&graph.at("adjacency"), a)?), None),
        (None, Some(e)) => (None, Some(edges(&graph.at("edges"), e)?)),
        (None, None) => (None, None),
    };
    let ctrl = Table::open(
        section("controller")?,
        root.key("controller"),
        "[controller]",
        CONTROLLER_KEYS,
    )?;
    Ok(ScenarioDesc {
        m,
        t_end,
        dt,
        recording: Recording {
            every,
            trajectory,
            events,
        },
        settle_tol,
        events: event_mode,
        definitions,
        leader,
        followers,
        follower_table,
        adjacency,
        edges,
        pinning,
        law: string(&ctrl.at("law"), ctrl.req("law", "[controller]")?)?,
        k: number(&ctrl.at("K"), ctrl.req("K", "[controller]")?)?,
        tau: number(&ctrl.at("tau"), ctrl.req("tau", "[controller]")?)?,
        trigger,
    })
}

/// `simulation.events` and the options of a located run (their ranges are checked in
/// `Scenario::with_events`); `zeno_dwell` defaults to `dt`.
fn read_events(sim: &Table<'_>, dt: f64) -> Result<Events, SimError> {
    let name = |key: &str| sim.opt(key).map(|v| string(&sim.at(key), v)).transpose();
    let method = match name("method")?.as_deref() {
        None => None,
        Some("rk4") => Some(Method::Rk4),
        Some("dopri5") => Some(Method::Dopri5),
        Some(other) => {
            return Err(err(
                &sim.at("method"),
                format!("unknown method {other:?}; expected \"rk4\" or \"dopri5\""),
            ));
        }
    };
    match name("events")?.as_deref() {
        None | Some("sampled") => {
            if let Some(key) = LOCATED_KEYS.iter().find(|k| sim.opt(k).is_some()) {
                return Err(err(
                    &sim.at(key),
                    "applies to located runs only; set simulation.events = \"located\" (or remove it)",
                ));
            }
            if method == Some(Method::Dopri5) {
                return Err(err(
                    &sim.at("method"),
                    "\"dopri5\" needs simulation.events = \"located\"; sampled runs step with \"rk4\" on the grid",
                ));
            }
            Ok(Events::Sampled)
        }
        Some("located") => {
            let d = Located::defaults(dt);
            let num = |key: &str, default: f64| match sim.opt(key) {
                Some(v) => number(&sim.at(key), v),
                None => Ok(default),
            };
            let on_zeno = match name("on_zeno")?.as_deref() {
                None | Some("error") => OnZeno::Error,
                Some("stop") => OnZeno::Stop,
                Some("regularize") => OnZeno::Regularize,
                Some(other) => {
                    return Err(err(
                        &sim.at("on_zeno"),
                        format!(
                            "unknown on_zeno {other:?}; expected \"error\", \"stop\" or \"regularize\""
                        ),
                    ));
                }
            };
            Ok(Events::Located(Located {
                method: method.unwrap_or(d.method),
                rtol: num("rtol", d.rtol)?,
                atol: num("atol", d.atol)?,
                event_tol: num("event_tol", d.event_tol)?,
                zeno_count: match sim.opt("zeno_count") {
                    Some(v) => count(&sim.at("zeno_count"), v)?,
                    None => d.zeno_count,
                },
                zeno_tol: num("zeno_tol", d.zeno_tol)?,
                on_zeno,
                zeno_dwell: num("zeno_dwell", d.zeno_dwell)?,
            }))
        }
        Some(other) => Err(err(
            &sim.at("events"),
            format!("unknown events {other:?}; expected \"sampled\" or \"located\""),
        )),
    }
}

fn disturbance(t: &Table<'_>, m: usize) -> Result<Vec<String>, SimError> {
    match t.opt("disturbance") {
        Some(v) => expressions(&t.at("disturbance"), v, m, true),
        None => Ok(vec![String::from("0"); m]),
    }
}

fn definitions(v: &Value) -> Result<Vec<(String, String)>, SimError> {
    let path = FieldPath::root().key("definitions");
    let Value::Table(entries) = v else {
        return Err(err(
            &path,
            format!("[definitions] must be a table, got {}", v.describe()),
        ));
    };
    entries
        .iter()
        .map(|(name, src)| Ok((name.clone(), string(&path.key(name), src)?)))
        .collect()
}

/// A trigger table: `rule`, its parameters and the options. Without `rule` and with a
/// `base` (a follower's or kind's own trigger), its keys change those of `base`.
fn trigger(v: &Value, path: FieldPath, base: Option<&Value>) -> Result<TriggerDesc, SimError> {
    let Value::Table(entries) = v else {
        return Err(err(
            &path,
            format!("a trigger must be a table, got {}", v.describe()),
        ));
    };
    let merged: Vec<(String, Value)>;
    let entries: &[(String, Value)] = match base {
        Some(Value::Table(b)) if !entries.iter().any(|(k, _)| k == "rule") => {
            let mut all = b.clone();
            for (k, value) in entries {
                let i = Value::entry(&mut all, k);
                all[i].1 = value.clone();
            }
            merged = all;
            &merged
        }
        _ => entries,
    };
    let get = |key: &str| entries.iter().find(|(k, _)| k == key).map(|(_, v)| v);
    let rule = match get("rule") {
        Some(v) => string(&path.key("rule"), v)?,
        None => return Err(err(&path.key("rule"), "missing key 'rule' in [trigger]")),
    };
    let mut params = Vec::new();
    for (key, value) in entries {
        if key != "rule" && !TRIGGER_OPTIONS.contains(&key.as_str()) {
            params.push((key.clone(), number(&path.key(key), value)?));
        }
    }
    Ok(TriggerDesc {
        rule,
        params,
        signal: match get("signal") {
            Some(v) => string(&path.key("signal"), v)?,
            None => String::from(DEFAULT_SIGNAL),
        },
        mode: get("mode")
            .map(|v| string(&path.key("mode"), v))
            .transpose()?,
        min_interval: match get("min_interval") {
            Some(v) => number(&path.key("min_interval"), v)?,
            None => 0.0,
        },
        max_interval: match get("max_interval") {
            Some(v) => number(&path.key("max_interval"), v)?,
            None => f64::INFINITY,
        },
    })
}

fn follower_list(v: &Value, m: usize, base: &Value) -> Result<Vec<AgentDesc>, SimError> {
    let path = FieldPath::root().key("followers");
    let Value::List(items) = v else {
        let got = match v {
            Value::Table(entries) => {
                let keys: Vec<&str> = entries.iter().map(|(k, _)| k.as_str()).collect();
                format!("a table of {} (no 'kinds')", quoted_list(&keys))
            }
            other => other.describe(),
        };
        return Err(err(
            &path,
            format!(
                "expected an array of [[followers]] tables, or a follower table of columns (kinds, kind, x0, offset), got {got}"
            ),
        ));
    };
    let mut out = Vec::with_capacity(items.len());
    for (k, f) in items.iter().enumerate() {
        let fp = path.index(k + 1);
        let label = format!("[[followers]] (follower {})", k + 1);
        let t = Table::open(f, fp.clone(), &label, FOLLOWER_KEYS)?;
        let x0 = vector(&t.at("x0"), t.req("x0", &label)?, m, false)?;
        if x0.len() != m {
            return Err(err(
                &t.at("x0"),
                format!(
                    "has {} components but the leader's x0 has {m} (m = {m})",
                    x0.len()
                ),
            ));
        }
        out.push(AgentDesc {
            dynamics: expressions(&t.at("dynamics"), t.req("dynamics", &label)?, m, false)?,
            x0,
            offset: match t.opt("offset") {
                Some(v) => vector(&t.at("offset"), v, m, true)?,
                None => vec![0.0; m],
            },
            disturbance: disturbance(&t, m)?,
            trigger: t
                .opt("trigger")
                .map(|v| trigger(v, t.at("trigger"), Some(base)))
                .transpose()?,
        });
    }
    Ok(out)
}

fn follower_table(v: &Value, m: usize, base: &Value) -> Result<FollowerTable, SimError> {
    let path = FieldPath::root().key("followers");
    let label = "the follower table";
    let t = Table::open(v, path.clone(), label, TABLE_KEYS)?;
    let kinds_path = t.at("kinds");
    let Value::List(kind_items) = t.req("kinds", label)? else {
        return Err(wrong(
            &kinds_path,
            "a list of kinds",
            t.req("kinds", label)?,
        ));
    };
    let mut kinds = Vec::with_capacity(kind_items.len());
    for (q, k) in kind_items.iter().enumerate() {
        let kp = kinds_path.index(q);
        let kl = format!("kind {q} of the follower table");
        let kt = Table::open(k, kp, &kl, KIND_KEYS)?;
        kinds.push(FollowerKind {
            dynamics: expressions(&kt.at("dynamics"), kt.req("dynamics", &kl)?, m, false)?,
            disturbance: disturbance(&kt, m)?,
            trigger: kt
                .opt("trigger")
                .map(|v| trigger(v, kt.at("trigger"), Some(base)))
                .transpose()?,
        });
    }
    let kind = list::<u32>(&t.at("kind"), t.req("kind", label)?, |k| {
        path.index(k + 1).key("kind")
    })?;
    let n = kind.len();
    let column = |name: &str, default: Option<f64>| -> Result<Vec<f64>, SimError> {
        let at = t.at(name);
        let entry = |q: usize| {
            let f = path.index(q / m + 1).key(name);
            if m == 1 { f } else { f.index(q % m) }
        };
        match (t.opt(name), default) {
            (None, Some(d)) => Ok(vec![d; n * m]),
            (None, None) => Err(err(&at, format!("missing key {} in {label}", quoted(name)))),
            (Some(Value::Int(_) | Value::Float(_)), Some(_)) => {
                Ok(vec![
                    number(&at, t.opt(name).unwrap_or(&Value::Int(0)))?;
                    n * m
                ])
            }
            (Some(Value::List(rows)), _)
                if m > 1
                    && rows
                        .iter()
                        .all(|r| matches!(r, Value::List(_) | Value::Floats(_))) =>
            {
                let mut out = Vec::with_capacity(n * m);
                for (i, row) in rows.iter().enumerate() {
                    let rp = path.index(i + 1).key(name);
                    let r = list::<f64>(&rp, row, |c| rp.index(c))?;
                    if r.len() != m {
                        return Err(err(&rp, format!("needs m = {m} values, got {}", r.len())));
                    }
                    out.extend(r);
                }
                Ok(out)
            }
            (Some(v), _) => list::<f64>(&at, v, entry),
        }
    };
    Ok(FollowerTable {
        kinds,
        kind,
        x0: column("x0", None)?,
        offset: column("offset", Some(0.0))?,
    })
}

/// Row-major N x N from a list of rows.
fn adjacency(path: &FieldPath, v: &Value) -> Result<Vec<f64>, SimError> {
    let Value::List(rows) = v else {
        return Err(wrong(path, "a list of rows (lists of numbers)", v));
    };
    let n = rows.len();
    let mut out = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        let rp = path.index(i);
        let r = list::<f64>(&rp, row, |j| rp.index(j))?;
        if r.len() != n {
            return Err(err(
                &rp,
                format!("every row needs {n} entries (N x N), got {}", r.len()),
            ));
        }
        out.extend(r);
    }
    Ok(out)
}

/// `[[i, j, a_ij], ...]` (followers 1..N), or the columns `{i, j, w}`.
fn edges(path: &FieldPath, v: &Value) -> Result<Vec<(usize, usize, f64)>, SimError> {
    if let Value::Table(_) = v {
        let t = Table::open(v, path.clone(), "the edge columns", EDGE_COLUMNS)?;
        let entry = |k: usize| path.index(k);
        let label = "the edge columns";
        let i = list::<u32>(&t.at("i"), t.req("i", label)?, entry)?;
        let j = list::<u32>(&t.at("j"), t.req("j", label)?, entry)?;
        let w = list::<f64>(&t.at("w"), t.req("w", label)?, entry)?;
        if i.len() != j.len() || i.len() != w.len() {
            return Err(err(
                path,
                format!(
                    "the columns i, j, w need equal lengths, got {}, {}, {}",
                    i.len(),
                    j.len(),
                    w.len()
                ),
            ));
        }
        return Ok(i
            .iter()
            .zip(&j)
            .zip(&w)
            .map(|((&i, &j), &w)| (i as usize, j as usize, w))
            .collect());
    }
    let Value::List(items) = v else {
        return Err(wrong(path, "a list of [i, j, a_ij]", v));
    };
    let mut out = Vec::with_capacity(items.len());
    for (k, e) in items.iter().enumerate() {
        let ep = path.index(k);
        let row: Vec<Value>;
        let triple = match e {
            Value::Floats(c) if c.len() == 3 => {
                row = c.iter().map(|&x| Value::Float(x)).collect();
                &row
            }
            Value::List(p) if p.len() == 3 => p,
            Value::List(p) => {
                return Err(err(
                    &ep,
                    format!("expected [i, j, a_ij], got {} values", p.len()),
                ));
            }
            _ => return Err(wrong(&ep, "an [i, j, a_ij] triple", e)),
        };
        out.push((
            index(&ep.index(0), &triple[0])?,
            index(&ep.index(1), &triple[1])?,
            number(&ep.index(2), &triple[2])?,
        ));
    }
    Ok(out)
}

/// Sets `path` of the tree to `value`: a key of a table (added when missing, with the
/// tables on the way), an entry of a list, a follower by its number 1..N, or one
/// follower's `x0`/`offset`/`kind` in a follower table. A table replaces the whole table
/// it is set to (a trigger with another rule, a whole `[controller]`). `dt`, `t_end`,
/// `record_every`, `record` and `settle_tol` stand for `simulation.*`.
pub fn apply_override(tree: &mut Value, path: &FieldPath, value: Value) -> Result<(), SimError> {
    let path = canonical_override(path.clone());
    if path.is_root() {
        return Err(err(&path, "an override needs a key"));
    }
    if let [Seg::Key(f), Seg::Index(i), Seg::Key(col)] = path.segments()
        && f == "followers"
        && matches!(tree.get("followers"), Some(Value::Table(_)))
    {
        return set_table_follower(tree, &path, *i, col, value);
    }
    let mut node = tree;
    let segs = path.segments();
    for (depth, seg) in segs.iter().enumerate() {
        let last = depth + 1 == segs.len();
        let shown = path.prefix(depth + 1);
        let is_followers = depth == 1 && matches!(&segs[0], Seg::Key(k) if k == "followers");
        node = match (seg, node) {
            (Seg::Key(k), Value::Table(entries)) => {
                let i = Value::entry(entries, k);
                &mut entries[i].1
            }
            (Seg::Index(i), Value::List(items)) => {
                let pos = if is_followers {
                    i.checked_sub(1)
                } else {
                    Some(*i)
                };
                let len = items.len();
                match pos.and_then(|p| items.get_mut(p)) {
                    Some(item) => item,
                    None if is_followers => {
                        return Err(err(
                            &shown,
                            format!("no follower {i} (followers are 1..{len})"),
                        ));
                    }
                    None => {
                        return Err(err(&shown, format!("no entry {i} (the list has {len})")));
                    }
                }
            }
            (Seg::Index(i), Value::Floats(c)) if last => {
                let len = c.len();
                let x = number(&shown, &value)?;
                return match c.get_mut(*i) {
                    Some(slot) => {
                        *slot = x;
                        Ok(())
                    }
                    None => Err(err(&shown, format!("no entry {i} (the list has {len})"))),
                };
            }
            (_, other) => {
                return Err(err(
                    &shown,
                    format!(
                        "cannot override {path}: {} is {}, not a table or a list",
                        path.prefix(depth),
                        other.describe()
                    ),
                ));
            }
        };
        if last {
            *node = value;
            return Ok(());
        }
    }
    Ok(())
}

/// One follower's `x0`, `offset` or `kind` in a follower table.
fn set_table_follower(
    tree: &mut Value,
    path: &FieldPath,
    i: usize,
    col: &str,
    value: Value,
) -> Result<(), SimError> {
    let m = match tree.get("leader").and_then(|l| l.get("x0")) {
        Some(Value::List(v)) => v.len().max(1),
        Some(Value::Floats(v)) => v.len().max(1),
        _ => 1,
    };
    let Some(Value::Table(entries)) = tree.get_mut("followers") else {
        return Err(err(path, "the followers are not a table"));
    };
    let n = match entries.iter().find(|(k, _)| k == "kind").map(|(_, v)| v) {
        Some(Value::Indices(c)) => c.len(),
        Some(Value::List(c)) => c.len(),
        _ => 0,
    };
    if i == 0 || i > n {
        return Err(err(path, format!("no follower {i} (followers are 1..{n})")));
    }
    let (width, wanted) = match col {
        "kind" => (1, "an integer"),
        "x0" | "offset" => (m, "m numbers"),
        other => {
            return Err(err(
                path,
                format!(
                    "cannot override {} of one follower of a table; a table holds kind, x0 and offset per follower",
                    quoted(other)
                ),
            ));
        }
    };
    let values: Vec<f64> = match (&value, width) {
        (Value::Int(_) | Value::Float(_), _) => vec![number(path, &value)?; width],
        _ => list::<f64>(path, &value, |c| path.index(c))?,
    };
    if values.len() != width {
        return Err(err(
            path,
            format!("expected {wanted}, got {}", value.describe()),
        ));
    }
    let slot = Value::entry(entries, col);
    let start = (i - 1) * width;
    match &mut entries[slot].1 {
        Value::Floats(c) if c.len() == n * width => {
            c[start..start + width].copy_from_slice(&values);
        }
        Value::Indices(c) if col == "kind" => {
            c[i - 1] = to_u32(path, index(path, &value)?)?;
        }
        other => {
            // A scalar or list column: expanded to a full column first.
            let mut full = match other {
                Value::Int(_) | Value::Float(_) => vec![number(path, other)?; n * width],
                _ => list::<f64>(path, other, |c| path.index(c))?,
            };
            if full.len() != n * width {
                return Err(err(
                    path,
                    format!(
                        "the column {col} has {} values, not N m = {}",
                        full.len(),
                        n * width
                    ),
                ));
            }
            full[start..start + width].copy_from_slice(&values);
            *other = Value::Floats(full);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    fn t(entries: &[(&str, Value)]) -> Value {
        Value::Table(
            entries
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
        )
    }

    #[test]
    fn the_located_keys_are_those_after_method() {
        assert_eq!(SIMULATION_KEYS[EVERY_RUN - 1], "method");
        assert_eq!(LOCATED_KEYS.first(), Some(&"rtol"));
        assert_eq!(LOCATED_KEYS.last(), Some(&"zeno_dwell"));
        assert_eq!(LOCATED_KEYS.len(), SIMULATION_KEYS.len() - EVERY_RUN);
    }

    #[test]
    fn an_override_sets_a_key_and_a_table_replaces_a_table() {
        let mut tree = t(&[(
            "trigger",
            t(&[
                ("rule", Value::Str("static".into())),
                ("c0", Value::Float(1.0)),
            ]),
        )]);
        apply_override(&mut tree, &"trigger.c0".into(), Value::Float(2.0)).unwrap();
        assert_eq!(
            tree.get("trigger").unwrap().get("c0"),
            Some(&Value::Float(2.0))
        );
        let periodic = t(&[
            ("rule", Value::Str("periodic".into())),
            ("h", Value::Float(0.1)),
        ]);
        apply_override(&mut tree, &"trigger".into(), periodic.clone()).unwrap();
        assert_eq!(tree.get("trigger"), Some(&periodic));
        apply_override(&mut tree, &"dt".into(), Value::Float(0.5)).unwrap();
        assert_eq!(
            tree.get("simulation").unwrap().get("dt"),
            Some(&Value::Float(0.5))
        );
    }
}
