//! The scenario format (docs/scenario.md), read once: a [`Value`] tree (a parsed TOML
//! file or a Python dict) becomes a [`ScenarioDesc`]. This is the only place that knows
//! the keys, their defaults, their types and the messages about them; value ranges are
//! checked where the values are built ([`ScenarioDesc::build`]).
//!
//! Overrides (sweeps, `with_overrides`) are applied to the tree ([`Overridden`]) and
//! the tree is read again; nothing else converts a scenario. A read scenario is
//! written back out as a tree in its canonical form ([`canonical`]), each section by
//! the writer beside its reader.
//!
//! This file holds the keys of every table and their defaults, and reads and writes the
//! whole scenario section by section; in `schema/`: `values.rs` reads values (their
//! types and the messages about them) and makes those of the canonical form,
//! `sections.rs` `[simulation]`, `[definitions]`, `[controller]` and trigger tables,
//! `agents.rs` the leader and the followers, `graph.rs` the graph, `overrides.rs`
//! applies overrides to the tree (`set_path.rs` sets a value at a path of it, and
//! `follower_overrides.rs` one follower of a follower table).

mod agents;
mod follower_overrides;
mod graph;
mod overrides;
mod sections;
mod set_path;
mod values;

use std::format;
use std::vec::Vec;

use super::desc::ScenarioDesc;
use super::error::SimError;
use super::path::FieldPath;
use super::value::{Value, quoted};
use values::{Table, err};

pub use agents::{TableColumns, follower_columns};
pub use follower_overrides::OverrideNames;
pub use graph::{EdgeColumns, check_graph, edge_columns, graph_of};
pub use overrides::Overridden;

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
/// The key, set to `true`, by which a follower table says it stands for a list of
/// `[[followers]]` tables: the Python API reads a long list as a table (README, "Large
/// swarms"), and [`Overridden`] then overrides it, and names its errors, as the list
/// (docs/scenario.md, "Overrides and sweeps"). It is taken out of the tree before the
/// tree is read.
pub const AS_LIST: &str = "as_list";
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
/// The default of a trigger's `min_interval` (no dwell time).
pub const DEFAULT_MIN_INTERVAL: f64 = 0.0;
/// The default of a trigger's `max_interval` (no heartbeat).
pub const DEFAULT_MAX_INTERVAL: f64 = f64::INFINITY;
/// The default of `simulation.events`.
pub const DEFAULT_EVENTS: &str = "sampled";
/// The default of every component of an agent's `disturbance`.
pub const DEFAULT_DISTURBANCE: &str = "0";
/// The default of every component of a follower's `offset`.
pub const DEFAULT_OFFSET: f64 = 0.0;

/// The default of an optional key, as a value of its type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultValue {
    /// A count (`record_every`).
    Count(usize),
    /// A number.
    Number(f64),
    /// A name or an expression.
    Text(&'static str),
}

/// The defaults of the optional keys that the Python classes hold as keyword fields, by
/// `section.key` (`agent.disturbance` for a leader's and a follower's, `followers.offset`
/// for a follower's): exported to Python as `_etsmc.DEFAULTS`, whose classes take them.
pub const DEFAULTS: &[(&str, DefaultValue)] = &[
    (
        "simulation.record_every",
        DefaultValue::Count(DEFAULT_RECORD_EVERY),
    ),
    ("simulation.record", DefaultValue::Text(DEFAULT_RECORD)),
    (
        "simulation.settle_tol",
        DefaultValue::Number(DEFAULT_SETTLE_TOL),
    ),
    ("simulation.events", DefaultValue::Text(DEFAULT_EVENTS)),
    ("trigger.signal", DefaultValue::Text(DEFAULT_SIGNAL)),
    (
        "trigger.min_interval",
        DefaultValue::Number(DEFAULT_MIN_INTERVAL),
    ),
    (
        "trigger.max_interval",
        DefaultValue::Number(DEFAULT_MAX_INTERVAL),
    ),
    ("agent.disturbance", DefaultValue::Text(DEFAULT_DISTURBANCE)),
    ("followers.offset", DefaultValue::Number(DEFAULT_OFFSET)),
];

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
    let sim = sections::simulation(section("simulation")?)?;
    let definitions = match top.opt("definitions") {
        Some(v) => sections::definitions(v)?,
        None => Vec::new(),
    };
    let leader = agents::leader(section("leader")?)?;
    let m = leader.x0.len();
    let trigger_v = section("trigger")?;
    let trigger = sections::trigger(trigger_v, root.key("trigger"), None)?;
    let (followers, follower_table) = agents::followers(section("followers")?, m, trigger_v)?;
    let graph = graph::graph(section("graph")?)?;
    let control = sections::controller(section("controller")?)?;
    Ok(ScenarioDesc {
        m,
        t_end: sim.t_end,
        dt: sim.dt,
        recording: sim.recording,
        settle_tol: sim.settle_tol,
        events: sim.events,
        definitions,
        leader,
        followers,
        follower_table,
        adjacency: graph.adjacency,
        edges: graph.edges,
        pinning: graph.pinning,
        law: control.law,
        k: control.k,
        tau: control.tau,
        trigger,
    })
}

/// The canonical form of a read scenario, for the typed Python classes (and
/// `Scenario.to_dict`): every default written out, vectors as lists of m numbers,
/// expressions as lists of m strings, every trigger in full as `{rule, params, signal,
/// mode, min_interval, max_interval, own}` (`Null` where a follower has no trigger of its
/// own or a trigger no `mode`; `own` the keys a follower's or kind's trigger without
/// `rule` wrote, `Null` for one with its rule), a located run's options only for a
/// located run. A follower
/// table's `kind` is an index column and its `x0`, `offset` float columns; the edges are
/// the columns `{i, j, w}` when `edge_columns` (they were given so), else `[i, j, a_ij]`
/// triples; the pinning gains a float column with edge columns or a follower table.
///
/// The same keys as a scenario file (docs/scenario.md) except in triggers, whose
/// parameters are a table of their own here: with those flattened into the trigger, its
/// `Null`s left out, and of a trigger with `own` only those keys kept (it follows the
/// scenario's `[trigger]` for the others), [`read`] reads it back to the same scenario.
pub fn canonical(d: &ScenarioDesc, edge_columns: bool) -> Value {
    Value::table([
        ("simulation", sections::write_simulation(d)),
        ("definitions", sections::write_definitions(&d.definitions)),
        ("graph", graph::write_graph(d, edge_columns)),
        ("leader", agents::write_leader(&d.leader)),
        (
            "followers",
            agents::write_followers(&d.followers, d.follower_table.as_ref()),
        ),
        ("controller", sections::write_controller(d)),
        ("trigger", sections::write_trigger(Some(&d.trigger))),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_located_keys_are_those_after_method() {
        assert_eq!(SIMULATION_KEYS[EVERY_RUN - 1], "method");
        assert_eq!(LOCATED_KEYS.first(), Some(&"rtol"));
        assert_eq!(LOCATED_KEYS.last(), Some(&"zeno_dwell"));
        assert_eq!(LOCATED_KEYS.len(), SIMULATION_KEYS.len() - EVERY_RUN);
    }
}
