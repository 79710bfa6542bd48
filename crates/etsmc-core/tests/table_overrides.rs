//! Overrides of one follower of a follower table (docs/scenario.md, "Overrides and
//! sweeps"): any key of a follower can be overridden, and the run equals the run of the
//! list of followers written by hand with that follower changed; errors name the path
//! as the override wrote it, as they do for the list.
#![cfg(feature = "sim")]

use std::sync::atomic::AtomicBool;

use etsmc_core::sim::schema::{AS_LIST, Overridden, follower_columns, read};
use etsmc_core::sim::{FieldPath, SimError, SimOutput, Value, run, sweep_overrides};

/// Followers in the scenarios below.
const N: usize = 12;

fn s(text: &str) -> Value {
    Value::Str(text.into())
}

fn f(x: f64) -> Value {
    Value::Float(x)
}

fn table(entries: &[(&str, Value)]) -> Value {
    Value::Table(
        entries
            .iter()
            .map(|(k, v)| ((*k).into(), v.clone()))
            .collect(),
    )
}

/// The two kinds the followers are of; kind 1 changes `c0` of the scenario's trigger.
fn kind(q: u32) -> Vec<(&'static str, Value)> {
    match q {
        0 => vec![
            ("dynamics", s("-x + sin(t)")),
            ("disturbance", s("0.1*cos(3*t)")),
        ],
        _ => vec![
            ("dynamics", s("0.1*sin(x) + cos(t)")),
            ("trigger", table(&[("c0", f(1e-3))])),
        ],
    }
}

/// Follower i's (1..N) kind: follower 5 alone is of kind 2, the others irregularly of
/// kinds 0 and 1 (followers 3 and 10 of kind 1).
fn kind_of(i: usize) -> u32 {
    if i == 5 {
        2
    } else {
        ((i * i + i) % 7 % 2) as u32
    }
}

fn x0(i: usize) -> f64 {
    (i % 5) as f64 - 2.0
}

/// Kind 2: follower 5's alone.
fn kinds() -> Vec<Vec<(&'static str, Value)>> {
    vec![
        kind(0),
        kind(1),
        vec![
            ("dynamics", s("-0.5*x")),
            ("trigger", table(&[("rule", s("periodic")), ("h", f(4e-3))])),
        ],
    ]
}

/// A scenario of m = 1 with `followers` on a chain, follower 1 pinned.
fn scenario(followers: Value) -> Value {
    let edges: Vec<Value> = (2..=N)
        .map(|i| Value::List(vec![Value::Int(i as i64), Value::Int(i as i64 - 1), f(1.0)]))
        .collect();
    let mut pinning = vec![0.0; N];
    pinning[0] = 1.0;
    table(&[
        (
            "simulation",
            table(&[("t_end", f(0.3)), ("dt", f(1e-3)), ("record", s("full"))]),
        ),
        (
            "leader",
            table(&[("dynamics", s("cos(t)")), ("x0", f(0.0))]),
        ),
        ("followers", followers),
        (
            "graph",
            table(&[
                ("edges", Value::List(edges)),
                ("pinning", Value::Floats(pinning)),
            ]),
        ),
        (
            "controller",
            table(&[("law", s("cancel")), ("K", f(5.0)), ("tau", f(0.5))]),
        ),
        (
            "trigger",
            table(&[
                ("rule", s("sinha2017")),
                ("g1", f(0.8)),
                ("g2", f(0.8)),
                ("c0", f(1e-4)),
                ("c1", f(0.2)),
                ("beta", f(1.0)),
            ]),
        ),
    ])
}

/// The followers as a follower table.
fn as_table() -> Value {
    let kinds = kinds().iter().map(|k| table(k)).collect();
    scenario(table(&[
        ("kinds", Value::List(kinds)),
        ("kind", Value::Indices((1..=N).map(kind_of).collect())),
        ("x0", Value::Floats((1..=N).map(x0).collect())),
    ]))
}

/// The same followers as a list of `[[followers]]` tables, each changed by `change`
/// (the follower's number and its table) first: the scenario written by hand.
fn as_list(change: impl Fn(usize, &mut Vec<(String, Value)>)) -> Value {
    let kinds = kinds();
    let followers = (1..=N)
        .map(|i| {
            let mut t: Vec<(String, Value)> = kinds[kind_of(i) as usize]
                .iter()
                .map(|(k, v)| ((*k).into(), v.clone()))
                .collect();
            t.push(("x0".into(), f(x0(i))));
            change(i, &mut t);
            Value::Table(t)
        })
        .collect();
    scenario(Value::List(followers))
}

/// Sets `key` of a follower's table written by hand.
fn put(t: &mut Vec<(String, Value)>, key: &str, value: Value) {
    match t.iter_mut().find(|(k, _)| k == key) {
        Some(slot) => slot.1 = value,
        None => t.push((key.into(), value)),
    }
}

fn output(tree: &Value) -> SimOutput {
    run(&read(tree).unwrap().build().unwrap()).unwrap()
}

fn overridden(tree: Value, overrides: &[(&str, Value)]) -> Overridden {
    let mut out = Overridden::new(tree);
    for (path, value) in overrides {
        out.apply(&FieldPath::from(*path), value.clone()).unwrap();
    }
    out
}

/// The run of the table with `overrides` applied; its description was read and built
/// through [`Overridden`].
fn overridden_output(overrides: &[(&str, Value)]) -> (SimOutput, Overridden) {
    let t = overridden(as_table(), overrides);
    let desc = t.read().unwrap();
    (run(&desc.build().unwrap()).unwrap(), t)
}

/// The number of kinds and the kind column of an overridden table.
fn kinds_and_column(t: &Overridden) -> (usize, Vec<u32>) {
    let followers = t.tree.get("followers").unwrap();
    let Some(Value::List(kinds)) = followers.get("kinds") else {
        panic!("no kinds")
    };
    let Some(Value::Indices(kind)) = followers.get("kind") else {
        panic!("no kind column")
    };
    (kinds.len(), kind.clone())
}

/// Debug text: exact decimal forms of every number of the runs.
fn same(a: &SimOutput, b: &SimOutput) {
    assert!(a.trajectory.is_some() && a.events.is_some());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

#[test]
fn the_followers_share_kinds_as_the_tests_assume() {
    let of = |q| (1..=N).filter(|&i| kind_of(i) == q).count();
    assert_eq!(of(2), 1);
    for i in 2..=4 {
        assert!(
            (1..=N).any(|j| j != i && kind_of(j) == kind_of(i)),
            "follower {i} shares its kind"
        );
    }
    // Unchanged, the table runs as the list (the premise of the tests below).
    same(&output(&as_table()), &output(&as_list(|_, _| {})));
}

#[test]
fn one_followers_dynamics_disturbance_and_trigger_as_written_by_hand() {
    let cases: Vec<(&str, Value)> = vec![
        ("followers[3].dynamics", s("-2*x + cos(t)")),
        ("followers[3].disturbance", s("0.3*sin(t)")),
        (
            "followers[3].trigger",
            table(&[("rule", s("periodic")), ("h", f(5e-3))]),
        ),
        ("followers[3].trigger.c0", f(2e-2)),
        ("followers[4].trigger.c1", f(0.01)),
        ("followers[3].trigger.min_interval", f(0.02)),
    ];
    let unchanged = format!("{:?}", output(&as_table()));
    for (key, value) in cases {
        let (got, t) = overridden_output(&[(key, value.clone())]);
        assert!(format!("{got:?}") != unchanged, "{key} changes the run");
        let i: usize = key[10..11].parse().unwrap();
        let field = key.rsplit_once("].").unwrap().1;
        let want = output(&as_list(|j, ft| {
            if j != i {
                return;
            }
            match field.split_once('.') {
                None => put(ft, field, value.clone()),
                // A trigger key: the follower's own trigger table with it set (added when
                // the follower has none), as docs/scenario.md says of a trigger without a
                // rule.
                Some((_, key)) => {
                    let mut trig = match ft.iter().find(|(k, _)| k == "trigger") {
                        Some((_, Value::Table(t))) => t.clone(),
                        _ => Vec::new(),
                    };
                    put(&mut trig, key, value.clone());
                    put(ft, "trigger", Value::Table(trig));
                }
            }
        }));
        same(&got, &want);
        let (kinds, column) = kinds_and_column(&t);
        assert_eq!(kinds, 4, "{key}: one kind of its own appended");
        assert_eq!(column[i - 1], 3, "{key}");
        assert!(
            (1..=N)
                .filter(|&j| j != i)
                .all(|j| column[j - 1] == kind_of(j))
        );
    }
}

#[test]
fn overrides_of_one_follower_share_its_own_kind() {
    let overrides = [
        ("followers[3].dynamics", s("-2*x")),
        ("followers[3].trigger.c0", f(2e-2)),
        ("followers[3].disturbance", s("0.2")),
        ("followers[3].x0", f(1.5)),
    ];
    let (got, t) = overridden_output(&overrides);
    let want = output(&as_list(|i, ft| {
        if i == 3 {
            put(ft, "dynamics", s("-2*x"));
            let mut trig = match ft.iter().find(|(k, _)| k == "trigger") {
                Some((_, Value::Table(t))) => t.clone(),
                _ => Vec::new(),
            };
            put(&mut trig, "c0", f(2e-2));
            put(ft, "trigger", Value::Table(trig));
            put(ft, "disturbance", s("0.2"));
            put(ft, "x0", f(1.5));
        }
    }));
    same(&got, &want);
    assert_eq!(
        kinds_and_column(&t).0,
        4,
        "one kind for the follower, not one per override"
    );
    // Follower 5 has kind 2 alone: it is changed in place, no kind is added.
    let (got, t) = overridden_output(&[
        ("followers[5].dynamics", s("-3*x")),
        ("followers[5].trigger.h", f(2e-3)),
    ]);
    let want = output(&as_list(|i, ft| {
        if i == 5 {
            put(ft, "dynamics", s("-3*x"));
            put(
                ft,
                "trigger",
                table(&[("rule", s("periodic")), ("h", f(2e-3))]),
            );
        }
    }));
    same(&got, &want);
    assert_eq!(kinds_and_column(&t), (3, (1..=N).map(kind_of).collect()));
}

#[test]
fn a_whole_follower_replaced() {
    let new = table(&[
        ("dynamics", s("-x")),
        ("x0", f(3.0)),
        ("trigger", table(&[("rule", s("static")), ("c0", f(1e-2))])),
    ]);
    let (got, _) = overridden_output(&[("followers[4]", new.clone())]);
    let Value::Table(new) = new else {
        unreachable!()
    };
    let want = output(&as_list(|i, ft| {
        if i == 4 {
            *ft = new.clone();
        }
    }));
    same(&got, &want);
}

fn error(overrides: &[(&str, Value)], tree: Value) -> SimError {
    let mut t = Overridden::new(tree);
    for (path, value) in overrides {
        if let Err(e) = t.apply(&FieldPath::from(*path), value.clone()) {
            return e;
        }
    }
    match t.read() {
        Err(e) => e,
        Ok(desc) => match desc.build() {
            Err(e) => t.names.name(e),
            Ok(_) => panic!("{overrides:?}: expected an error"),
        },
    }
}

/// The variant and field of an error (what a Python user sees as the class and `field`).
fn class_and_field(e: &SimError) -> (&'static str, String) {
    match e {
        SimError::Config { field, .. } => ("config", field.to_string()),
        SimError::Expression { field, .. } => ("expression", field.to_string()),
        other => panic!("expected a configuration error, got {other:?}"),
    }
}

#[test]
fn an_invalid_value_is_named_as_the_list_names_it() {
    let cases: Vec<(Vec<(&str, Value)>, &str)> = vec![
        (
            vec![("followers[3].dynamics", s("sin(x) + sine(t)"))],
            "followers[3].dynamics",
        ),
        (
            vec![("followers[3].dynamics", Value::Int(5))],
            "followers[3].dynamics",
        ),
        (
            vec![("followers[3].disturbance", s("x"))],
            "followers[3].disturbance",
        ),
        (
            vec![("followers[3].trigger.c0", f(-1.0))],
            "followers[3].trigger.c0",
        ),
        (
            vec![("followers[3].trigger.c0", s("big"))],
            "followers[3].trigger.c0",
        ),
        (
            vec![("followers[4].trigger.foo", f(1.0))],
            "followers[4].trigger.foo",
        ),
        (
            vec![("followers[3].trigger", table(&[("rule", s("periodic"))]))],
            "followers[3].trigger.h",
        ),
        (
            vec![("followers[3].trigger", f(1.0))],
            "followers[3].trigger",
        ),
        (
            vec![("followers[5].trigger.rule", s("often"))],
            "followers[5].trigger.rule",
        ),
        // The second override of the same follower is the bad one.
        (
            vec![
                ("followers[3].trigger.c0", f(2e-2)),
                ("followers[3].dynamics", s("x +")),
            ],
            "followers[3].dynamics",
        ),
    ];
    for (overrides, field) in cases {
        let of_table = error(&overrides, as_table());
        let of_list = error(&overrides, as_list(|_, _| {}));
        assert_eq!(
            class_and_field(&of_table),
            class_and_field(&of_list),
            "{overrides:?}"
        );
        assert_eq!(class_and_field(&of_table).1, field, "{overrides:?}");
        assert!(!of_table.to_string().contains("kind"), "{of_table}");
        if let (SimError::Expression { column: a, .. }, SimError::Expression { column: b, .. }) =
            (&of_table, &of_list)
        {
            assert_eq!(a, b);
        }
    }
    // A key no follower has, and a follower out of range (as for x0).
    let e = error(&[("followers[3].dynamic", s("-x"))], as_table());
    assert_eq!(class_and_field(&e).1, "followers[3].dynamic");
    assert!(e.to_string().contains("'dynamics'"), "{e}");
    for key in [
        "followers[13].dynamics",
        "followers[13].x0",
        "followers[0].trigger.c0",
    ] {
        let e = error(&[(key, s("-x"))], as_table());
        // Named `followers[i]`, as the list names it.
        let n = key[10..12].trim_end_matches(']');
        assert_eq!(class_and_field(&e).1, format!("followers[{n}]"));
        assert_eq!(e, error(&[(key, s("-x"))], as_list(|_, _| {})));
        assert!(
            e.to_string()
                .contains(&format!("no follower {n} (followers are 1..{N})")),
            "{e}"
        );
    }
}

#[test]
fn a_kind_given_to_another_follower_is_named_as_a_kind_again() {
    // Follower 3's own kind (3) is given to follower 4 too: its error is the kind's.
    let e = error(
        &[
            ("followers[3].dynamics", s("x +")),
            ("followers[4].kind", Value::Int(3)),
        ],
        as_table(),
    );
    assert_eq!(class_and_field(&e).1, "followers.kinds[3].dynamics");
}

#[test]
fn a_sweep_over_one_followers_dynamics_runs_as_written_by_hand() {
    let values = ["-x", "-2*x + sin(t)", "0.5*cos(x)"];
    let runs: Vec<_> = values
        .iter()
        .map(|v| vec![(FieldPath::from("followers[2].dynamics"), s(v))])
        .collect();
    let base = Overridden::new(as_table());
    let out = sweep_overrides(&base, &runs, false, Some(2), &AtomicBool::new(false));
    for (got, v) in out.into_iter().zip(values) {
        let want = output(&as_list(|i, ft| {
            if i == 2 {
                put(ft, "dynamics", s(v));
            }
        }));
        same(&got.unwrap().unwrap(), &want);
    }
    // A bad run's error names the follower.
    let bad = vec![vec![(
        FieldPath::from("followers[2].dynamics"),
        s("sine(x)"),
    )]];
    let out = sweep_overrides(&base, &bad, true, Some(1), &AtomicBool::new(false));
    let e = out.into_iter().next().unwrap().unwrap().unwrap_err();
    assert_eq!(
        class_and_field(&e),
        ("expression", "followers[2].dynamics".into())
    );
}

#[test]
fn one_component_of_a_followers_state_in_a_table_of_m_2() {
    let mut tree = as_table();
    let Value::Table(top) = &mut tree else {
        unreachable!()
    };
    for (k, v) in top.iter_mut() {
        match k.as_str() {
            "leader" => {
                *v = table(&[
                    ("dynamics", Value::List(vec![s("x[1]"), s("-x[0]")])),
                    ("x0", Value::Floats(vec![0.0, 1.0])),
                ])
            }
            "followers" => {
                *v = table(&[
                    (
                        "kinds",
                        Value::List(vec![table(&[(
                            "dynamics",
                            Value::List(vec![s("x[1]"), s("-sin(x[0])")]),
                        )])]),
                    ),
                    ("kind", Value::Indices(vec![0; N])),
                    (
                        "x0",
                        Value::Floats((0..2 * N).map(|k| k as f64 * 0.1).collect()),
                    ),
                    ("offset", f(0.5)),
                ]);
            }
            _ => {}
        }
    }
    let t = overridden(
        tree.clone(),
        &[
            ("followers[2].x0[1]", f(7.0)),
            ("followers[3].offset[0]", f(-1.0)),
        ],
    );
    let followers = t.tree.get("followers").unwrap();
    let Some(Value::Floats(x)) = followers.get("x0") else {
        panic!()
    };
    let Some(Value::Floats(o)) = followers.get("offset") else {
        panic!()
    };
    let mut want_x: Vec<f64> = (0..2 * N).map(|k| k as f64 * 0.1).collect();
    want_x[3] = 7.0;
    let mut want_o = vec![0.5; 2 * N];
    want_o[4] = -1.0;
    assert_eq!((x, o), (&want_x, &want_o));
    let e = error(&[("followers[2].x0[2]", f(1.0))], tree);
    assert_eq!(class_and_field(&e).1, "followers[2].x0[2]");
}

/// The followers of `tree` replaced by `followers`.
fn with_followers(mut tree: Value, followers: Value) -> Value {
    let Value::Table(top) = &mut tree else {
        unreachable!()
    };
    for (k, v) in top.iter_mut() {
        if k == "followers" {
            *v = followers.clone();
        }
    }
    tree
}

/// The error of reading and building `tree` as it is (no override): the reader's own
/// words.
fn read_error(tree: &Value) -> SimError {
    match read(tree) {
        Err(e) => e,
        Ok(desc) => match desc.build() {
            Err(e) => e,
            Ok(_) => panic!("expected the tree to be refused"),
        },
    }
}

#[test]
fn a_bad_column_entry_is_named_by_the_reader_when_another_follower_is_overridden() {
    // x0 = [1.0, "a", 3, ...]: follower 2's entry is not a number.
    let mut x: Vec<Value> = (1..=N).map(|i| f(x0(i))).collect();
    x[1] = s("a");
    let kinds = kinds().iter().map(|k| table(k)).collect();
    let followers = table(&[
        ("kinds", Value::List(kinds)),
        ("kind", Value::Indices((1..=N).map(kind_of).collect())),
        ("x0", Value::List(x)),
    ]);
    let tree = with_followers(as_table(), followers);
    let want = read_error(&tree);
    assert_eq!(class_and_field(&want).1, "followers[2].x0");
    let got = error(&[("followers[1].x0", f(5.0))], tree);
    assert_eq!(got, want);

    // m = 2, x0 as rows, follower 2's row of one value: the reader's row check.
    let mut tree = as_table();
    let Value::Table(top) = &mut tree else {
        unreachable!()
    };
    for (k, v) in top.iter_mut() {
        match k.as_str() {
            "leader" => {
                *v = table(&[
                    ("dynamics", Value::List(vec![s("x[1]"), s("-x[0]")])),
                    ("x0", Value::Floats(vec![0.0, 1.0])),
                ])
            }
            "followers" => {
                let mut rows: Vec<Value> =
                    (0..N).map(|i| Value::Floats(vec![i as f64, 1.0])).collect();
                rows[1] = Value::Floats(vec![3.0]);
                *v = table(&[
                    (
                        "kinds",
                        Value::List(vec![table(&[(
                            "dynamics",
                            Value::List(vec![s("x[1]"), s("-x[0]")]),
                        )])]),
                    ),
                    ("kind", Value::Indices(vec![0; N])),
                    ("x0", Value::List(rows)),
                ]);
            }
            _ => {}
        }
    }
    let want = read_error(&tree);
    assert_eq!(class_and_field(&want).1, "followers[2].x0");
    let got = error(&[("followers[1].x0[0]", f(5.0))], tree);
    assert_eq!(got, want);
}

#[test]
fn a_kind_that_does_not_exist_is_named_as_the_reader_names_it() {
    let mut kind: Vec<u32> = (1..=N).map(kind_of).collect();
    kind[3] = 7;
    let kinds = kinds().iter().map(|k| table(k)).collect();
    let followers = table(&[
        ("kinds", Value::List(kinds)),
        ("kind", Value::Indices(kind)),
        ("x0", Value::Floats((1..=N).map(x0).collect())),
    ]);
    let tree = with_followers(as_table(), followers);
    let want = read_error(&tree);
    assert_eq!(class_and_field(&want).1, "followers[4].kind");
    // Follower 4's own kind is looked up when its dynamics are overridden.
    let got = error(&[("followers[4].dynamics", s("-x"))], tree);
    assert_eq!(got, want);
}

/// The follower table marked as standing for the list of `[[followers]]` tables (as the
/// Python API reads a long list).
fn marked() -> Value {
    let mut tree = as_table();
    let Value::Table(top) = &mut tree else {
        unreachable!()
    };
    for (k, v) in top.iter_mut() {
        if let (true, Value::Table(entries)) = (k == "followers", v) {
            entries.push((AS_LIST.into(), Value::Bool(true)));
        }
    }
    tree
}

#[test]
fn a_table_that_stands_for_a_list_is_read_as_the_table() {
    assert_eq!(
        Overridden::new(marked()).read().unwrap(),
        read(&as_table()).unwrap()
    );
    // Only `true` marks it: anything else is the reader's unknown key.
    let mut tree = as_table();
    let Value::Table(top) = &mut tree else {
        unreachable!()
    };
    for (k, v) in top.iter_mut() {
        if let (true, Value::Table(entries)) = (k == "followers", v) {
            entries.push((AS_LIST.into(), Value::Int(1)));
        }
    }
    let e = Overridden::new(tree).read().unwrap_err();
    assert_eq!(class_and_field(&e).1, format!("followers.{AS_LIST}"));
}

#[test]
fn a_table_that_stands_for_a_list_is_overridden_as_the_list() {
    let cases: Vec<Vec<(&str, Value)>> = vec![
        vec![("followers[3].kind", Value::Int(0))],
        vec![("followers[3].dynamic", s("-x"))],
        vec![("followers[3].x0", Value::List(vec![f(1.0), f(2.0)]))],
        vec![("followers[3].offset", Value::List(vec![f(1.0), f(2.0)]))],
        vec![("followers[3].x0[1]", f(2.0))],
        vec![("followers[13].dynamics", s("-x"))],
        vec![("followers[13]", table(&[("x0", f(1.0))]))],
        vec![("followers[0].x0", f(1.0))],
        vec![("followers[3]", table(&[("x0", f(1.0))]))],
        vec![(
            "followers[3]",
            table(&[
                ("x0", f(1.0)),
                ("dynamics", s("-x")),
                ("kind", Value::Int(0)),
            ]),
        )],
        vec![("followers[3]", table(&[("dynamics", s("-x"))]))],
        vec![("followers[3]", f(1.0))],
        vec![("followers[3][0]", f(1.0))],
        vec![("followers.kinds", Value::List(vec![]))],
        vec![("followers.kind", Value::List(vec![]))],
        vec![("followers.x0", f(1.0))],
        // Follower 3 is not pinned: its own trigger's error is its own, as in a list.
        vec![
            ("controller.law", s("local")),
            ("trigger.signal", s("sigma")),
            ("followers[3].trigger.signal", s("tracking")),
        ],
    ];
    for overrides in cases {
        let want = error(&overrides, as_list(|_, _| {}));
        let got = error(&overrides, marked());
        assert_eq!(got, want, "{overrides:?}");
    }
}

/// Follower 3's and the leader's x0 after `overrides`.
fn states(tree: Value, overrides: &[(&str, Value)]) -> (Vec<f64>, Vec<f64>) {
    let desc = overridden(tree, overrides).read().unwrap();
    let follower = match &desc.follower_table {
        Some(t) => t.x0[2..3].to_vec(),
        None => desc.followers[2].x0.clone(),
    };
    (follower, desc.leader.x0.clone())
}

#[test]
fn one_component_of_a_vector_of_m_1_written_as_a_number() {
    let overrides = [("followers[3].x0[0]", f(2.5)), ("leader.x0[0]", f(-1.0))];
    let want = (vec![2.5], vec![-1.0]);
    for tree in [as_list(|_, _| {}), as_table(), marked()] {
        assert_eq!(states(tree, &overrides), want);
    }
    // An offset written as one number for all m: one component of it.
    let t = overridden(
        as_list(|_, _| {}),
        &[
            ("followers[3].offset", f(0.5)),
            ("followers[3].offset[0]", f(1.5)),
        ],
    );
    assert_eq!(t.read().unwrap().followers[2].offset, vec![1.5]);
    for key in ["followers[3].x0[1]", "leader.x0[1]"] {
        let want = error(&[(key, f(1.0))], as_list(|_, _| {}));
        assert_eq!(class_and_field(&want).1, key);
        assert!(
            want.to_string().contains("no entry 1 (the list has 1)"),
            "{want}"
        );
        if key.starts_with("followers") {
            assert_eq!(error(&[(key, f(1.0))], as_table()), want);
            assert_eq!(error(&[(key, f(1.0))], marked()), want);
        }
    }
}

#[test]
fn the_columns_of_a_table_are_refused_with_a_kind_of_another_dimension() {
    let bad = table(&[("dynamics", Value::List(vec![s("-x"), s("-x")]))]);
    let followers = table(&[
        ("kinds", Value::List(vec![table(&kind(0)), bad])),
        (
            "kind",
            Value::Indices((1..=N).map(|i| (i % 2) as u32).collect()),
        ),
        ("x0", Value::Floats((1..=N).map(x0).collect())),
    ]);
    let want = read_error(&with_followers(as_table(), followers.clone()));
    assert_eq!(class_and_field(&want).1, "followers.kinds[1].dynamics");
    let got = follower_columns(&followers, 1)
        .err()
        .expect("a kind of m = 2 refused");
    assert_eq!(got, want);
}
