//! A value set at a path of a scenario's tree (an override, docs/scenario.md,
//! "Overrides and sweeps"): keys of tables, added when missing; entries of lists, the
//! followers by their number 1..N.

use std::format;
use std::string::String;
use std::vec;

use super::values::{err, number};
use crate::sim::error::SimError;
use crate::sim::path::{FieldPath, Seg};
use crate::sim::value::Value;

/// Sets `path`, from its segment `from` on, of `node` (the value at the path's first
/// `from` segments) to `value`; errors name the whole `path`. Followers are counted
/// 1..N in `followers[i]`, every other list from 0.
pub(super) fn set_path(
    node: &mut Value,
    path: &FieldPath,
    from: usize,
    value: Value,
) -> Result<(), SimError> {
    let segs = path.segments();
    if from >= segs.len() {
        *node = value;
        return Ok(());
    }
    let m = if from == 0 { dimension(node) } else { 1 };
    let mut node = node;
    for (depth, seg) in segs.iter().enumerate().skip(from) {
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
                    None if is_followers => return Err(no_follower(&shown, *i, len)),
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
            (Seg::Index(c), node @ (Value::Int(_) | Value::Float(_)))
                if last && vector_field(&segs[..depth]) =>
            {
                // A vector of m = 1 written as a number is a list of one (an offset
                // written as one number, a list of m equal ones).
                let x = number(&shown, node)?;
                let len = match &segs[depth - 1] {
                    Seg::Key(k) if k == "offset" => m,
                    _ => 1,
                };
                if *c >= len {
                    return Err(err(&shown, format!("no entry {c} (the list has {len})")));
                }
                let mut v = vec![x; len];
                v[*c] = number(&shown, &value)?;
                *node = Value::Floats(v);
                return Ok(());
            }
            (Seg::Key(k), other @ (Value::List(_) | Value::Floats(_))) => {
                return Err(by_position(path, depth, k, &other.describe()));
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

/// The state dimension of the tree `root`: the length of the leader's `x0` (1 when it
/// is not a list; the reader refuses what is wrong with it).
pub(super) fn dimension(root: &Value) -> usize {
    match root.get("leader").and_then(|l| l.get("x0")) {
        Some(Value::List(v)) => v.len().max(1),
        Some(Value::Floats(v)) => v.len().max(1),
        _ => 1,
    }
}

/// `segs` name a vector of numbers of an agent: `leader.x0`, `followers[i].x0`,
/// `followers[i].offset`.
fn vector_field(segs: &[Seg]) -> bool {
    match segs {
        [Seg::Key(l), Seg::Key(x)] => l == "leader" && x == "x0",
        [Seg::Key(f), Seg::Index(_), Seg::Key(x)] => {
            f == "followers" && (x == "x0" || x == "offset")
        }
        _ => false,
    }
}

/// No follower `i` in a list of `n`; `shown` is `followers[i]`.
pub(super) fn no_follower(shown: &FieldPath, i: usize, n: usize) -> SimError {
    err(shown, format!("no follower {i} (followers are 1..{n})"))
}

/// `path` names an entry of the list at its first `depth` segments (`described`, as
/// [`Value::describe`] says) by the key `k`: a list's entries are named by position,
/// `followers[1]`, not `followers.1`.
pub(super) fn by_position(path: &FieldPath, depth: usize, k: &str, described: &str) -> SimError {
    let at = path.prefix(depth);
    let hint = match k.parse::<usize>() {
        Ok(i) => {
            let mut fixed = at.index(i);
            for seg in &path.segments()[depth + 1..] {
                fixed = match seg {
                    Seg::Key(k) => fixed.key(k),
                    Seg::Index(c) => fixed.index(*c),
                };
            }
            format!(
                "; write {fixed} (as a key of the overrides dict: a keyword argument cannot name a position)"
            )
        }
        Err(_) => String::new(),
    };
    err(
        &path.prefix(depth + 1),
        format!(
            "cannot override {path}: {at} is {described}, whose entries are named by position \
             in brackets, not by a key{hint}"
        ),
    )
}
