//! Overrides (sweeps, `with_overrides`): a value set at a path of the scenario's tree,
//! which is then read again.

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use super::SIMULATION_KEYS;
use super::values::{err, index, list, number, to_u32};
use crate::sim::error::SimError;
use crate::sim::path::{FieldPath, Seg};
use crate::sim::value::{Value, quoted};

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
            (Seg::Key(k), other @ (Value::List(_) | Value::Floats(_))) => {
                // A list's entries are named by position: `followers[1]`, not `followers.1`.
                let at = path.prefix(depth);
                let hint = match k.parse::<usize>() {
                    Ok(i) => format!("; write {at}[{i}]"),
                    Err(_) => String::new(),
                };
                return Err(err(
                    &shown,
                    format!(
                        "cannot override {path}: {at} is {}, whose entries are named by position \
                         in brackets, not by a key{hint}",
                        other.describe()
                    ),
                ));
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
