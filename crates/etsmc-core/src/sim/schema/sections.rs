//! The sections of settings: `[simulation]` (with a located run's options),
//! `[definitions]`, `[controller]`, and trigger tables (the scenario's `[trigger]`, and a
//! follower's or kind's own, which may change only some keys of the scenario's); each
//! reader followed by its writer of the canonical form ([`super::canonical`]).

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use super::values::{Table, count, err, integer, number, string, text, texts};
use super::{
    CONTROLLER_KEYS, DEFAULT_EVENTS, DEFAULT_MAX_INTERVAL, DEFAULT_MIN_INTERVAL, DEFAULT_RECORD,
    DEFAULT_RECORD_EVERY, DEFAULT_SETTLE_TOL, DEFAULT_SIGNAL, LOCATED_KEYS, SIMULATION_KEYS,
    TRIGGER_OPTIONS,
};
use crate::sim::desc::{ScenarioDesc, TriggerDesc};
use crate::sim::dopri::Method;
use crate::sim::error::SimError;
use crate::sim::events::{Events, Located, OnZeno};
use crate::sim::path::FieldPath;
use crate::sim::scenario::Recording;
use crate::sim::value::Value;

/// What `[simulation]` says: the time grid, what to keep, the settling tolerance and
/// the kind of events (with a located run's options).
pub(super) struct Simulation {
    pub(super) t_end: f64,
    pub(super) dt: f64,
    pub(super) recording: Recording,
    pub(super) settle_tol: f64,
    pub(super) events: Events,
}

/// `[simulation]`.
pub(super) fn simulation(v: &Value) -> Result<Simulation, SimError> {
    let sim = Table::section(v, "simulation", SIMULATION_KEYS)?;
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
    Ok(Simulation {
        t_end,
        dt,
        recording: Recording {
            every,
            trajectory,
            events,
        },
        settle_tol,
        events: read_events(&sim, dt)?,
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
        None | Some(DEFAULT_EVENTS) => {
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

/// `[simulation]` written out: every key every run takes; a located run's options only
/// for a located run, and its `zeno_dwell` only when it is not `dt` (left out at its
/// default, so that it follows `dt` in sweeps).
pub(super) fn write_simulation(d: &ScenarioDesc) -> Value {
    let record = match (d.recording.trajectory, d.recording.events) {
        (true, _) => "full",
        (false, true) => "events",
        (false, false) => "summary",
    };
    let mut sim = vec![
        ("t_end", Value::Float(d.t_end)),
        ("dt", Value::Float(d.dt)),
        ("record_every", integer(d.recording.every)),
        ("record", text(record)),
        ("settle_tol", Value::Float(d.settle_tol)),
    ];
    if let Events::Located(p) = &d.events {
        sim.extend([
            ("events", text(d.events.name())),
            ("method", text(p.method.name())),
            ("rtol", Value::Float(p.rtol)),
            ("atol", Value::Float(p.atol)),
            ("event_tol", Value::Float(p.event_tol)),
            ("zeno_count", integer(p.zeno_count)),
            ("zeno_tol", Value::Float(p.zeno_tol)),
            ("on_zeno", text(p.on_zeno.name())),
        ]);
        if p.zeno_dwell != d.dt {
            sim.push(("zeno_dwell", Value::Float(p.zeno_dwell)));
        }
    }
    Value::table(sim)
}

pub(super) fn definitions(v: &Value) -> Result<Vec<(String, String)>, SimError> {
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

/// `[definitions]` written out: each name and its expression, in their order.
pub(super) fn write_definitions(definitions: &[(String, String)]) -> Value {
    Value::Table(
        definitions
            .iter()
            .map(|(name, src)| (name.clone(), text(src)))
            .collect(),
    )
}

/// What `[controller]` says: the law and the reaching law's gain and exponent.
pub(super) struct Control {
    pub(super) law: String,
    pub(super) k: f64,
    pub(super) tau: f64,
}

/// `[controller]`.
pub(super) fn controller(v: &Value) -> Result<Control, SimError> {
    let ctrl = Table::section(v, "controller", CONTROLLER_KEYS)?;
    Ok(Control {
        law: string(&ctrl.at("law"), ctrl.req("law", "[controller]")?)?,
        k: number(&ctrl.at("K"), ctrl.req("K", "[controller]")?)?,
        tau: number(&ctrl.at("tau"), ctrl.req("tau", "[controller]")?)?,
    })
}

/// `[controller]` written out.
pub(super) fn write_controller(d: &ScenarioDesc) -> Value {
    Value::table([
        ("law", text(&d.law)),
        ("K", Value::Float(d.k)),
        ("tau", Value::Float(d.tau)),
    ])
}

/// A trigger table: `rule`, its parameters and the options. Without `rule` and with a
/// `base` (a follower's or kind's own trigger), its keys change those of `base`.
pub(super) fn trigger(
    v: &Value,
    path: FieldPath,
    base: Option<&Value>,
) -> Result<TriggerDesc, SimError> {
    let Value::Table(entries) = v else {
        return Err(err(
            &path,
            format!("a trigger must be a table, got {}", v.describe()),
        ));
    };
    let merged: Vec<(String, Value)>;
    let mut own = None;
    let entries: &[(String, Value)] = match base {
        Some(Value::Table(b)) if !entries.iter().any(|(k, _)| k == "rule") => {
            own = Some(entries.iter().map(|(k, _)| k.clone()).collect());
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
            None => DEFAULT_MIN_INTERVAL,
        },
        max_interval: match get("max_interval") {
            Some(v) => number(&path.key("max_interval"), v)?,
            None => DEFAULT_MAX_INTERVAL,
        },
        own,
    })
}

/// A trigger written out in full, as `{rule, params, signal, mode, min_interval,
/// max_interval, own}` (its parameters as a table of their own, `mode` `Null` for the
/// rule's default; `own` the list of the keys a follower's trigger without `rule` wrote,
/// which are all a file writes of it, or `Null` for a trigger with its rule); `Null` for
/// no trigger of its own.
pub(super) fn write_trigger(t: Option<&TriggerDesc>) -> Value {
    let Some(t) = t else {
        return Value::Null;
    };
    let params = t
        .params
        .iter()
        .map(|(k, v)| (k.clone(), Value::Float(*v)))
        .collect();
    Value::table([
        ("rule", text(&t.rule)),
        ("params", Value::Table(params)),
        ("signal", text(&t.signal)),
        ("mode", t.mode.as_deref().map_or(Value::Null, text)),
        ("min_interval", Value::Float(t.min_interval)),
        ("max_interval", Value::Float(t.max_interval)),
        (
            "own",
            t.own.as_ref().map_or(Value::Null, |keys| texts(keys)),
        ),
    ])
}
