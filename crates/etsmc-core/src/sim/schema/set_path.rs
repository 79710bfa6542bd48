//! A value set at a path of a scenario's tree (an override, docs/scenario.md,
//! "Overrides and sweeps"): keys of tables, added when missing; entries of lists, the
//! followers by their number 1..N.

use std::format;
use std::string::String;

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
                    Ok(i) => {
                        let mut fixed = at.index(i);
                        for seg in &segs[depth + 1..] {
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
