//! A trigger the graph refuses (a tracking-error trigger on a follower the leader does
//! not pin, under the local law) is named where the key at fault was written: in the
//! follower's (or its kind's) own trigger if that trigger wrote it, else in the
//! scenario's `[trigger]` with the follower's number in the message, also for a
//! follower's trigger without `rule`, which takes the keys it leaves out from
//! `[trigger]` (docs/scenario.md, "A follower's own trigger").
#![cfg(feature = "sim")]

use etsmc_core::sim::{Value, schema};

mod common;

use common::{f, s, t};

/// Two followers under the local law: follower 1 pinned, follower 2 listening to
/// follower 1 only (not pinned, so it cannot use the tracking error). The scenario's
/// trigger is the static rule on `signal`; follower 2's own trigger (or its kind's, with
/// `table`) is `own`, follower 1's is the scenario's.
fn scenario(signal: &str, own: Value, table: bool) -> Value {
    let followers = if table {
        t(&[
            (
                "kinds",
                Value::List(vec![
                    t(&[("dynamics", s("0"))]),
                    t(&[("dynamics", s("-x")), ("trigger", own)]),
                ]),
            ),
            ("kind", Value::List(vec![Value::Int(0), Value::Int(1)])),
            ("x0", Value::List(vec![f(1.0), f(-1.0)])),
        ])
    } else {
        Value::List(vec![
            t(&[("dynamics", s("0")), ("x0", f(1.0))]),
            t(&[("dynamics", s("-x")), ("x0", f(-1.0)), ("trigger", own)]),
        ])
    };
    t(&[
        ("simulation", t(&[("t_end", f(0.1)), ("dt", f(1e-2))])),
        (
            "graph",
            t(&[
                (
                    "edges",
                    Value::List(vec![Value::List(vec![
                        Value::Int(2),
                        Value::Int(1),
                        f(1.0),
                    ])]),
                ),
                ("pinning", Value::List(vec![f(1.0), f(0.0)])),
            ]),
        ),
        ("leader", t(&[("dynamics", s("cos(t)")), ("x0", f(0.0))])),
        ("followers", followers),
        (
            "controller",
            t(&[("law", s("local")), ("K", f(5.0)), ("tau", f(0.5))]),
        ),
        (
            "trigger",
            t(&[
                ("rule", s("static")),
                ("c0", f(1e-2)),
                ("signal", s(signal)),
            ]),
        ),
    ])
}

/// The field and the message of the error building `tree` fails with.
fn refused(tree: &Value) -> (String, String) {
    let Err(e) = schema::read(tree).expect("the scenario reads").build() else {
        panic!("the local law refuses follower 2's tracking-error trigger");
    };
    (e.field().expect("a field is named"), e.to_string())
}

const REFUSAL: &str = "a tracking-error trigger";

#[test]
fn an_inherited_signal_of_a_list_followers_trigger_without_rule_is_the_scenarios() {
    let (field, message) = refused(&scenario("tracking", t(&[("c0", f(1e-3))]), false));
    assert_eq!(field, "trigger.signal");
    assert!(
        message.starts_with(&format!("trigger.signal: follower 2: {REFUSAL}")),
        "{message}"
    );
}

#[test]
fn a_signal_a_list_followers_trigger_without_rule_wrote_is_its_own() {
    let own = t(&[("c0", f(1e-3)), ("signal", s("tracking"))]);
    let (field, message) = refused(&scenario("sigma", own, false));
    assert_eq!(field, "followers[2].trigger.signal");
    assert!(
        message.starts_with(&format!("followers[2].trigger.signal: {REFUSAL}")),
        "{message}"
    );
}

#[test]
fn an_inherited_signal_of_a_kinds_trigger_without_rule_is_the_scenarios() {
    let (field, message) = refused(&scenario("tracking", t(&[("c0", f(1e-3))]), true));
    assert_eq!(field, "trigger.signal");
    assert!(
        message.starts_with(&format!("trigger.signal: follower 2: {REFUSAL}")),
        "{message}"
    );
}

#[test]
fn a_signal_a_kinds_trigger_without_rule_wrote_is_the_kinds() {
    let own = t(&[("signal", s("tracking"))]);
    let (field, message) = refused(&scenario("sigma", own, true));
    assert_eq!(field, "followers.kinds[1].trigger.signal");
    assert!(
        message.starts_with(&format!(
            "followers.kinds[1].trigger.signal: follower 2: {REFUSAL}"
        )),
        "{message}"
    );
}

#[test]
fn a_trigger_with_its_rule_owns_every_key_its_defaults_included() {
    // The periodic rule's signal is its default, the tracking error: the follower's own
    // (nothing of [trigger] is inherited), though it did not write it.
    let own = t(&[("rule", s("periodic")), ("h", f(1e-2))]);
    let (field, _) = refused(&scenario("sigma", own.clone(), false));
    assert_eq!(field, "followers[2].trigger.signal");
    let (field, message) = refused(&scenario("sigma", own, true));
    assert_eq!(field, "followers.kinds[1].trigger.signal");
    assert!(message.contains("follower 2: "), "{message}");
}

#[test]
fn the_same_scenarios_with_sigma_where_it_is_read_build() {
    for table in [false, true] {
        let tree = scenario("sigma", t(&[("c0", f(1e-3))]), table);
        schema::read(&tree)
            .unwrap()
            .build()
            .expect("sigma runs on follower 2");
        let own = t(&[("signal", s("sigma"))]);
        let tree = scenario("tracking", own, table);
        schema::read(&tree)
            .unwrap()
            .build()
            .expect("follower 2 owns sigma");
    }
}
