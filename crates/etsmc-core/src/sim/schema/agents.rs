//! The agents: `[leader]`, and the followers as a list of `[[followers]]` tables or as a
//! follower table of columns (a few kinds, and the kind, initial state and offset of
//! each follower); each reader followed by its writer of the canonical form
//! ([`super::canonical`]).

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use super::sections::{trigger, write_trigger};
use super::values::{Table, err, expressions, list, number, numbers, texts, vector, wrong};
use super::{
    DEFAULT_DISTURBANCE, DEFAULT_OFFSET, FOLLOWER_KEYS, KIND_KEYS, LEADER_KEYS, TABLE_KEYS,
};
use crate::sim::desc::{AgentDesc, FollowerKind, FollowerTable};
use crate::sim::error::SimError;
use crate::sim::path::FieldPath;
use crate::sim::value::{Value, quoted, quoted_list};

/// The state dimension: the length of the leader's `x0`.
fn dimension(path: &FieldPath, leader: &Table<'_>) -> Result<usize, SimError> {
    let x0 = leader.req("x0", "[leader]")?;
    Ok(vector(&path.key("x0"), x0, 1, false)?.len())
}

/// `[leader]`; its `x0` fixes the state dimension m.
pub(super) fn leader(v: &Value) -> Result<AgentDesc, SimError> {
    let leader_t = Table::section(v, "leader", LEADER_KEYS)?;
    let m = dimension(&leader_t.path, &leader_t)?;
    Ok(AgentDesc {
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
    })
}

/// `[leader]` written out.
pub(super) fn write_leader(leader: &AgentDesc) -> Value {
    Value::table([
        ("dynamics", texts(&leader.dynamics)),
        ("x0", numbers(&leader.x0)),
        ("disturbance", texts(&leader.disturbance)),
    ])
}

fn disturbance(t: &Table<'_>, m: usize) -> Result<Vec<String>, SimError> {
    match t.opt("disturbance") {
        Some(v) => expressions(&t.at("disturbance"), v, m, true),
        None => Ok(vec![String::from(DEFAULT_DISTURBANCE); m]),
    }
}

/// `followers`: a list of `[[followers]]` tables, or a follower table of columns (a
/// table with `kinds`); `base` is the scenario's trigger table, which a follower's or
/// kind's own trigger without a rule changes.
pub(super) fn followers(
    v: &Value,
    m: usize,
    base: &Value,
) -> Result<(Vec<AgentDesc>, Option<FollowerTable>), SimError> {
    Ok(match v {
        Value::Table(_) if v.get("kinds").is_some() => {
            (Vec::new(), Some(follower_table(v, m, base)?))
        }
        _ => (follower_list(v, m, base)?, None),
    })
}

/// `followers` written out: the list of `[[followers]]` tables (every key, `trigger`
/// `Null` for a follower without its own), or the follower table.
pub(super) fn write_followers(followers: &[AgentDesc], t: Option<&FollowerTable>) -> Value {
    if let Some(t) = t {
        return write_follower_table(t);
    }
    Value::List(
        followers
            .iter()
            .map(|f| {
                Value::table([
                    ("dynamics", texts(&f.dynamics)),
                    ("x0", numbers(&f.x0)),
                    ("offset", numbers(&f.offset)),
                    ("disturbance", texts(&f.disturbance)),
                    ("trigger", write_trigger(f.trigger.as_ref())),
                ])
            })
            .collect(),
    )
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
        let label = list_label(k + 1);
        let t = Table::open(f, fp.clone(), &label, FOLLOWER_KEYS)?;
        let x0 = vector(&t.at("x0"), t.req("x0", &label)?, m, false)?;
        if x0.len() != m {
            return Err(wrong_components(&t.at("x0"), x0.len(), m));
        }
        out.push(AgentDesc {
            dynamics: expressions(&t.at("dynamics"), t.req("dynamics", &label)?, m, false)?,
            x0,
            offset: match t.opt("offset") {
                Some(v) => vector(&t.at("offset"), v, m, true)?,
                None => vec![DEFAULT_OFFSET; m],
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

/// What follower `i` (1..N) of a list of `[[followers]]` tables is called in messages.
pub(super) fn list_label(i: usize) -> String {
    format!("[[followers]] (follower {i})")
}

/// A follower's `x0` at `path` has `got` components, not the leader's m.
pub(super) fn wrong_components(path: &FieldPath, got: usize, m: usize) -> SimError {
    err(
        path,
        format!("has {got} components but the leader's x0 has {m} (m = {m})"),
    )
}

fn follower_table(v: &Value, m: usize, base: &Value) -> Result<FollowerTable, SimError> {
    let label = TABLE_LABEL;
    let t = Table::open(v, FieldPath::root().key("followers"), label, TABLE_KEYS)?;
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
        let (kt, dynamics, disturbance) = kind_expressions(k, q, m)?;
        kinds.push(FollowerKind {
            dynamics,
            disturbance,
            trigger: kt
                .opt("trigger")
                .map(|v| trigger(v, kt.at("trigger"), Some(base)))
                .transpose()?,
        });
    }
    let TableColumns { kind, x0, offset } = columns(&t, m)?;
    Ok(FollowerTable {
        kinds,
        kind,
        x0,
        offset,
    })
}

/// Kind `q` (`k`, its table) of a follower table of dimension `m`: the table, opened
/// with its keys checked, and its dynamics and disturbance (m expressions each).
fn kind_expressions(
    k: &Value,
    q: usize,
    m: usize,
) -> Result<(Table<'_>, Vec<String>, Vec<String>), SimError> {
    let kp = FieldPath::root().key("followers").key("kinds").index(q);
    let kl = format!("kind {q} of {TABLE_LABEL}");
    let kt = Table::open(k, kp, &kl, KIND_KEYS)?;
    let dynamics = expressions(&kt.at("dynamics"), kt.req("dynamics", &kl)?, m, false)?;
    let disturbance = disturbance(&kt, m)?;
    Ok((kt, dynamics, disturbance))
}

/// What a follower table is called in messages.
pub(super) const TABLE_LABEL: &str = "the follower table";

/// The columns `kind`, `x0` and `offset` of a follower table (`x0` and `offset` N m
/// values, row-major), as its reader reads them (the kinds are read beside).
fn columns(t: &Table<'_>, m: usize) -> Result<TableColumns, SimError> {
    let kind = kind_column(t.req("kind", TABLE_LABEL)?)?;
    let n = kind.len();
    Ok(TableColumns {
        x0: float_column("x0", t.opt("x0"), n, m)?,
        offset: float_column("offset", t.opt("offset"), n, m)?,
        kind,
    })
}

/// A follower table's `kind` column `v`, follower i's entry named `followers[i].kind`.
pub(super) fn kind_column(v: &Value) -> Result<Vec<u32>, SimError> {
    let path = FieldPath::root().key("followers");
    list::<u32>(&path.key("kind"), v, |k| path.index(k + 1).key("kind"))
}

/// A follower table's float column `name` (`x0`, or `offset`, which a number stands for
/// in full and which is [`DEFAULT_OFFSET`] when missing) of `n` followers of dimension
/// `m`, `v` its value (`None` when missing): N m values row-major, as a flat list or as
/// N rows of m; follower i's entry is named `followers[i].x0` (`followers[i].x0[c]`
/// when m > 1). The number of values is [`FollowerTable::check_columns`]' to check.
pub(super) fn float_column(
    name: &str,
    v: Option<&Value>,
    n: usize,
    m: usize,
) -> Result<Vec<f64>, SimError> {
    let path = FieldPath::root().key("followers");
    let at = path.key(name);
    let broadcast = name == "offset";
    let entry = |q: usize| {
        let f = path.index(q / m + 1).key(name);
        if m == 1 { f } else { f.index(q % m) }
    };
    match v {
        None if broadcast => Ok(vec![DEFAULT_OFFSET; n * m]),
        None => Err(err(
            &at,
            format!("missing key {} in {TABLE_LABEL}", quoted(name)),
        )),
        Some(x @ (Value::Int(_) | Value::Float(_))) if broadcast => {
            Ok(vec![number(&at, x)?; n * m])
        }
        Some(Value::List(rows))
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
        Some(v) => list::<f64>(&at, v, entry),
    }
}

/// A follower table's columns: the kind of each follower, and their initial states and
/// offsets (N m values each, row-major).
pub struct TableColumns {
    /// The kind of each follower, N values.
    pub kind: Vec<u32>,
    /// Initial states, N m values.
    pub x0: Vec<f64>,
    /// Formation offsets, N m values.
    pub offset: Vec<f64>,
}

/// The columns `{kind, x0, offset}` of a follower table `{kinds, kind, x0, offset}` of
/// state dimension `m`, read and checked as the scenario's reader does: each kind's
/// dynamics and disturbance (m expressions; its trigger is read with the scenario's),
/// and the lengths, finite values and kind numbers of [`FollowerTable::check_columns`].
/// For the Python class of the table, which holds it apart from a scenario.
pub fn follower_columns(v: &Value, m: usize) -> Result<TableColumns, SimError> {
    let t = Table::open(
        v,
        FieldPath::root().key("followers"),
        TABLE_LABEL,
        TABLE_KEYS,
    )?;
    let kinds_path = t.at("kinds");
    let Value::List(kinds) = t.req("kinds", TABLE_LABEL)? else {
        return Err(wrong(
            &kinds_path,
            "a list of kinds",
            t.req("kinds", TABLE_LABEL)?,
        ));
    };
    for (q, k) in kinds.iter().enumerate() {
        kind_expressions(k, q, m)?;
    }
    let c = columns(&t, m)?;
    FollowerTable::check_columns(kinds.len(), m, &c.kind, &c.x0, &c.offset)?;
    Ok(c)
}

/// A follower table written out: its kinds as tables, `kind` as an index column, `x0`
/// and `offset` as float columns (N m values, row-major).
fn write_follower_table(t: &FollowerTable) -> Value {
    let kinds = t
        .kinds
        .iter()
        .map(|k| {
            Value::table([
                ("dynamics", texts(&k.dynamics)),
                ("disturbance", texts(&k.disturbance)),
                ("trigger", write_trigger(k.trigger.as_ref())),
            ])
        })
        .collect();
    Value::table([
        ("kinds", Value::List(kinds)),
        ("kind", Value::Indices(t.kind.clone())),
        ("x0", Value::Floats(t.x0.clone())),
        ("offset", Value::Floats(t.offset.clone())),
    ])
}
