//! The canonical form (`schema::canonical`) and the reader agree: a scenario read,
//! written out and read again is the same scenario, for the paper's example (an
//! adjacency), a located run, a follower table and edge columns; and the written tree
//! has the shapes the typed Python classes take (README, Contributor notes).
#![cfg(feature = "sim")]

use etsmc_core::sim::{Events, ScenarioDesc, Value, schema};

mod common;

use common::{f, s, t};

fn floats(v: &[f64]) -> Value {
    Value::List(v.iter().map(|&x| f(x)).collect())
}

fn list(v: &[Value]) -> Value {
    Value::List(v.to_vec())
}

/// The canonical form as a scenario file: every trigger's `params` flattened into it and
/// its `Null`s left out (docs/scenario.md writes a trigger's parameters beside its rule),
/// and of a follower's trigger that follows `[trigger]` (`own` a list) only its own keys.
fn as_file(mut tree: Value) -> Value {
    fn flat(trigger: &mut Value) {
        let Value::Table(entries) = trigger else {
            return;
        };
        let mut out = Vec::new();
        let mut own = None;
        for (k, v) in entries.drain(..) {
            match (k.as_str(), v) {
                ("params", Value::Table(params)) => out.extend(params),
                ("own", Value::List(keys)) => own = Some(keys),
                (_, Value::Null) => {}
                (_, v) => out.push((k, v)),
            }
        }
        if let Some(keys) = own {
            out.retain(|(k, _)| keys.contains(&Value::Str(k.clone())));
        }
        *entries = out;
    }
    let own = |item: &mut Value| {
        if let Some(trigger) = item.get_mut("trigger") {
            flat(trigger);
        }
    };
    if let Some(trigger) = tree.get_mut("trigger") {
        flat(trigger);
    }
    match tree.get_mut("followers") {
        Some(Value::List(items)) => items.iter_mut().for_each(own),
        Some(table) => {
            if let Some(Value::List(kinds)) = table.get_mut("kinds") {
                kinds.iter_mut().for_each(own);
            }
        }
        None => {}
    }
    tree
}

/// Reads `tree`, writes the scenario out, reads that again: both reads are the same
/// scenario. Returns the first read and the written tree.
fn round_trip(tree: &Value, edge_columns: bool) -> (ScenarioDesc, Value) {
    let first = schema::read(tree).expect("the scenario reads");
    let written = schema::canonical(&first, edge_columns);
    let again = schema::read(&as_file(written.clone())).expect("the written scenario reads");
    assert_eq!(again, first);
    (first, written)
}

const PAPER_DYNAMICS: [&str; 4] = [
    "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
    "0.1*sin(x) + cos(2*pi*t)",
    "-x*cos(t) - sin(x) - cos(x)",
    "sin(x) + cos(exp(-x*t))",
];

fn leader() -> Value {
    t(&[("dynamics", s("u0*cos(t) + 0.2*sin(x)")), ("x0", f(0.0))])
}

fn sinha2017() -> Value {
    t(&[
        ("rule", s("sinha2017")),
        ("g1", f(0.8)),
        ("g2", f(0.8)),
        ("c0", f(1e-4)),
        ("c1", f(0.2499)),
        ("beta", f(1.0)),
    ])
}

/// The paper's example (its section V) as a file gives it: defaults left out, numbers
/// for vectors of m = 1, the dense adjacency; follower 1's own trigger changes two keys
/// of the scenario's, follower 2's replaces it.
fn paper(simulation: Value) -> Value {
    let x0 = [10.0, -7.0, 4.0, -9.0];
    let followers: Vec<Value> = (0..4)
        .map(|i| {
            let mut keys = vec![
                ("dynamics", s(PAPER_DYNAMICS[i])),
                ("x0", f(x0[i])),
                ("disturbance", s("0.1*sin(t)")),
            ];
            if i == 0 {
                keys.push(("trigger", t(&[("c0", f(1e-2)), ("max_interval", f(0.5))])));
            }
            if i == 1 {
                keys.push((
                    "trigger",
                    t(&[("rule", s("periodic")), ("h", f(1e-2)), ("mode", s("gap"))]),
                ));
            }
            t(&keys)
        })
        .collect();
    let row = |r: [f64; 4]| floats(&r);
    t(&[
        ("simulation", simulation),
        (
            "definitions",
            t(&[("u0", s("2*cos(0.1*pi*t)/(1 + exp(-t))"))]),
        ),
        (
            "graph",
            t(&[
                (
                    "adjacency",
                    list(&[
                        row([0.0, 0.0, 1.0, 0.0]),
                        row([0.0, 0.0, 0.0, 1.0]),
                        row([0.0, 0.0, 0.0, 0.0]),
                        row([0.0, 0.0, 1.0, 0.0]),
                    ]),
                ),
                ("pinning", floats(&[1.0, 1.0, 0.0, 0.0])),
            ]),
        ),
        ("leader", leader()),
        ("followers", Value::List(followers)),
        (
            "controller",
            t(&[("law", s("paper")), ("K", f(1.0)), ("tau", f(0.5))]),
        ),
        ("trigger", sinha2017()),
    ])
}

fn grid() -> Value {
    t(&[("t_end", f(2.0)), ("dt", f(1e-3))])
}

#[test]
fn the_paper_example_reads_back_the_same_with_every_default_written_out() {
    let (desc, written) = round_trip(&paper(grid()), false);
    assert_eq!(desc.followers.len(), 4);
    // Every default written out, and no located option in a sampled run.
    assert_eq!(
        written.get("simulation"),
        Some(&t(&[
            ("t_end", f(2.0)),
            ("dt", f(1e-3)),
            ("record_every", Value::Int(1)),
            ("record", s("full")),
            ("settle_tol", f(1e-2)),
        ]))
    );
    assert_eq!(
        written.get("trigger"),
        Some(&t(&[
            ("rule", s("sinha2017")),
            (
                "params",
                t(&[
                    ("g1", f(0.8)),
                    ("g2", f(0.8)),
                    ("c0", f(1e-4)),
                    ("c1", f(0.2499)),
                    ("beta", f(1.0)),
                ])
            ),
            ("signal", s("tracking")),
            ("mode", Value::Null),
            ("min_interval", f(0.0)),
            ("max_interval", f(f64::INFINITY)),
            ("own", Value::Null),
        ]))
    );
    assert_eq!(
        written.get("leader"),
        Some(&t(&[
            ("dynamics", list(&[s("u0*cos(t) + 0.2*sin(x)")])),
            ("x0", floats(&[0.0])),
            ("disturbance", list(&[s("0")])),
        ]))
    );
    let Some(Value::List(followers)) = written.get("followers") else {
        panic!("the followers are a list: {written:?}");
    };
    // Follower 1's trigger is the scenario's with its two keys changed, in full, and
    // says which two keys are its own (it follows [trigger] for the others).
    let own = followers[0].get("trigger").unwrap();
    assert_eq!(own.get("rule"), Some(&s("sinha2017")));
    assert_eq!(own.get("params").unwrap().get("c0"), Some(&f(1e-2)));
    assert_eq!(own.get("params").unwrap().get("g1"), Some(&f(0.8)));
    assert_eq!(own.get("max_interval"), Some(&f(0.5)));
    assert_eq!(own.get("own"), Some(&list(&[s("c0"), s("max_interval")])));
    let replaced = followers[1].get("trigger").unwrap();
    assert_eq!(replaced.get("mode"), Some(&s("gap")));
    assert_eq!(replaced.get("own"), Some(&Value::Null));
    assert_eq!(followers[2].get("trigger"), Some(&Value::Null));
    assert_eq!(followers[3].get("offset"), Some(&floats(&[0.0])));
    let graph = written.get("graph").unwrap();
    assert_eq!(graph.get("pinning"), Some(&floats(&[1.0, 1.0, 0.0, 0.0])));
    assert_eq!(
        graph.get("adjacency"),
        Some(&list(&[
            floats(&[0.0, 0.0, 1.0, 0.0]),
            floats(&[0.0, 0.0, 0.0, 1.0]),
            floats(&[0.0, 0.0, 0.0, 0.0]),
            floats(&[0.0, 0.0, 1.0, 0.0]),
        ]))
    );
    assert_eq!(graph.get("edges"), None);
}

#[test]
fn a_located_run_writes_its_options_and_zeno_dwell_only_when_it_is_not_dt() {
    let sim = |dwell: Option<f64>| {
        let mut keys = vec![
            ("t_end", f(1.0)),
            ("dt", f(1e-3)),
            ("record", s("events")),
            ("record_every", Value::Int(5)),
            ("events", s("located")),
            ("method", s("dopri5")),
            ("rtol", f(1e-8)),
            ("zeno_count", Value::Int(7)),
            ("on_zeno", s("regularize")),
        ];
        if let Some(d) = dwell {
            keys.push(("zeno_dwell", f(d)));
        }
        t(&keys)
    };
    let (desc, written) = round_trip(&paper(sim(Some(2.5e-3))), false);
    let Events::Located(p) = desc.events else {
        panic!("a located run: {:?}", desc.events);
    };
    assert_eq!(p.zeno_dwell, 2.5e-3);
    let simulation = written.get("simulation").unwrap();
    let keys: Vec<&str> = match simulation {
        Value::Table(e) => e.iter().map(|(k, _)| k.as_str()).collect(),
        other => panic!("a table: {other:?}"),
    };
    assert_eq!(keys, schema::SIMULATION_KEYS);
    assert_eq!(simulation.get("zeno_dwell"), Some(&f(2.5e-3)));
    assert_eq!(simulation.get("record"), Some(&s("events")));
    assert_eq!(simulation.get("record_every"), Some(&Value::Int(5)));
    assert_eq!(simulation.get("method"), Some(&s("dopri5")));
    assert_eq!(simulation.get("zeno_count"), Some(&Value::Int(7)));
    assert_eq!(simulation.get("on_zeno"), Some(&s("regularize")));
    // Left out at dt (given or not), so that it follows dt.
    for dwell in [None, Some(1e-3)] {
        let (_, written) = round_trip(&paper(sim(dwell)), false);
        let simulation = written.get("simulation").unwrap();
        assert_eq!(simulation.get("zeno_dwell"), None);
        assert_eq!(simulation.get("on_zeno"), Some(&s("regularize")));
    }
    let summary = t(&[("t_end", f(1.0)), ("dt", f(1e-3)), ("record", s("summary"))]);
    let (_, written) = round_trip(&paper(summary), false);
    assert_eq!(
        written.get("simulation").unwrap().get("record"),
        Some(&s("summary"))
    );
}

/// Five followers of m = 2 as a follower table of two kinds (kind 1 with its own
/// trigger changing one key of the scenario's), and edges given as the columns
/// `{i, j, w}` or as triples.
fn swarm(edges: Value) -> Value {
    let kinds = list(&[
        t(&[("dynamics", list(&[s("-x1"), s("sin(t)")]))]),
        t(&[
            ("dynamics", list(&[s("0"), s("-x2")])),
            ("disturbance", s("0.1*cos(t)")),
            ("trigger", t(&[("c0", f(0.5))])),
        ]),
    ]);
    t(&[
        ("simulation", t(&[("t_end", f(0.5)), ("dt", f(1e-2))])),
        (
            "graph",
            t(&[
                ("edges", edges),
                ("pinning", floats(&[1.0, 0.0, 0.0, 0.0, 0.5])),
            ]),
        ),
        (
            "leader",
            t(&[
                ("dynamics", list(&[s("cos(t)"), s("0")])),
                ("x0", floats(&[0.0, 1.0])),
            ]),
        ),
        (
            "followers",
            t(&[
                ("kinds", kinds),
                ("kind", Value::Indices(vec![0, 1, 1, 0, 1])),
                (
                    "x0",
                    list(&[
                        floats(&[1.0, 2.0]),
                        floats(&[3.0, 4.0]),
                        floats(&[5.0, 6.0]),
                        floats(&[7.0, 8.0]),
                        floats(&[9.0, 10.0]),
                    ]),
                ),
                ("offset", f(0.25)),
            ]),
        ),
        (
            "controller",
            t(&[("law", s("local")), ("K", f(2.0)), ("tau", f(0.5))]),
        ),
        (
            "trigger",
            t(&[
                ("rule", s("static")),
                ("c0", f(1e-2)),
                ("min_interval", f(1e-3)),
            ]),
        ),
    ])
}

#[test]
fn a_follower_table_with_edge_columns_reads_back_the_same_as_columns() {
    let columns = t(&[
        ("i", Value::Indices(vec![2, 3, 4, 5])),
        ("j", Value::Indices(vec![1, 2, 3, 1])),
        ("w", Value::Floats(vec![1.0, 0.5, 1.0, 2.0])),
    ]);
    let (desc, written) = round_trip(&swarm(columns.clone()), true);
    let table = desc.follower_table.as_ref().expect("a follower table");
    assert_eq!(
        table.x0,
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    );
    let graph = written.get("graph").unwrap();
    assert_eq!(graph.get("edges"), Some(&columns));
    assert_eq!(
        graph.get("pinning"),
        Some(&Value::Floats(vec![1.0, 0.0, 0.0, 0.0, 0.5]))
    );
    let followers = written.get("followers").unwrap();
    assert_eq!(
        followers.get("kind"),
        Some(&Value::Indices(vec![0, 1, 1, 0, 1]))
    );
    assert_eq!(
        followers.get("x0"),
        Some(&Value::Floats(vec![
            1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0
        ]))
    );
    assert_eq!(
        followers.get("offset"),
        Some(&Value::Floats(vec![0.25; 10]))
    );
    let Some(Value::List(kinds)) = followers.get("kinds") else {
        panic!("the kinds are a list: {followers:?}");
    };
    assert_eq!(
        kinds[0],
        t(&[
            ("dynamics", list(&[s("-x1"), s("sin(t)")])),
            ("disturbance", list(&[s("0"), s("0")])),
            ("trigger", Value::Null),
        ])
    );
    let own = kinds[1].get("trigger").unwrap();
    assert_eq!(own.get("rule"), Some(&s("static")));
    assert_eq!(own.get("params"), Some(&t(&[("c0", f(0.5))])));
    assert_eq!(own.get("min_interval"), Some(&f(1e-3)));
    assert_eq!(own.get("own"), Some(&list(&[s("c0")])));
}

#[test]
fn edges_given_as_triples_are_written_as_triples() {
    let int = Value::Int;
    let triples = list(&[
        list(&[int(2), int(1), f(1.0)]),
        list(&[int(3), int(2), f(0.5)]),
        list(&[int(4), int(3), f(1.0)]),
        list(&[int(5), int(1), f(2.0)]),
    ]);
    let (desc, written) = round_trip(&swarm(triples.clone()), false);
    assert_eq!(
        desc.edges.as_deref(),
        Some(&[(2, 1, 1.0), (3, 2, 0.5), (4, 3, 1.0), (5, 1, 2.0)][..])
    );
    let graph = written.get("graph").unwrap();
    assert_eq!(graph.get("edges"), Some(&triples));
    // A follower table's pinning is a column even with edges as triples.
    assert_eq!(
        graph.get("pinning"),
        Some(&Value::Floats(vec![1.0, 0.0, 0.0, 0.0, 0.5]))
    );
}

/// `tree` with the scenario's `[trigger]` key `key` set to `v`.
fn with_trigger_key(mut tree: Value, key: &str, v: Value) -> Value {
    let Some(Value::Table(entries)) = tree.get_mut("trigger") else {
        panic!("a [trigger] table: {tree:?}");
    };
    match entries.iter_mut().find(|(k, _)| k == key) {
        Some(entry) => entry.1 = v,
        None => entries.push((key.to_string(), v)),
    }
    tree
}

fn param(t: Option<&etsmc_core::sim::TriggerDesc>, name: &str) -> Option<f64> {
    let t = t.expect("a trigger of its own");
    t.params.iter().find(|p| p.0 == name).map(|p| p.1)
}

#[test]
fn a_trigger_without_rule_written_out_still_follows_the_scenarios() {
    // Follower 1 of the paper's example sets c0 and max_interval and follows [trigger]
    // for the rest; follower 2 has a rule of its own. Written out and read again with
    // the scenario's c1 changed, follower 1 takes the new c1 (and keeps its c0), as the
    // file it was read from does.
    let (_, written) = round_trip(&paper(grid()), false);
    for tree in [paper(grid()), as_file(written)] {
        let changed = with_trigger_key(tree, "c1", f(0.1));
        let d = schema::read(&changed).expect("reads");
        assert_eq!(param(d.followers[0].trigger.as_ref(), "c1"), Some(0.1));
        assert_eq!(param(d.followers[0].trigger.as_ref(), "c0"), Some(1e-2));
        assert_eq!(param(d.followers[1].trigger.as_ref(), "h"), Some(1e-2));
    }
    // A follower table's kind too.
    let edges = list(&[list(&[Value::Int(2), Value::Int(1), f(1.0)])]);
    let (_, written) = round_trip(&swarm(edges), false);
    let changed = with_trigger_key(as_file(written), "min_interval", f(2e-3));
    let d = schema::read(&changed).expect("reads");
    let kinds = &d.follower_table.expect("a table").kinds;
    assert_eq!(kinds[1].trigger.as_ref().unwrap().min_interval, 2e-3);
    assert_eq!(param(kinds[1].trigger.as_ref(), "c0"), Some(0.5));
}
