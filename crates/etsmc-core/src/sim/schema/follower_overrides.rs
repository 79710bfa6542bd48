//! Overrides of one follower of a follower table (docs/scenario.md, "The follower table
//! (large swarms)" and "Overrides and sweeps"): its `x0`, `offset` and `kind` are
//! entries of the columns; any other key (`dynamics`, `disturbance`, `trigger` and what
//! is inside them) is set in a kind of its own, a copy of its kind, whose errors name
//! the follower.

use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use super::agents::{TABLE_LABEL, float_column, kind_column, list_label, wrong_components};
use super::set_path::{dimension, no_follower, set_path};
use super::values::{err, index, number, to_u32, unknown_key, vector};
use super::{DEFAULT_OFFSET, FOLLOWER_KEYS, KIND_KEYS};
use crate::sim::desc::{FollowerTable, check_len};
use crate::sim::error::SimError;
use crate::sim::path::{FieldPath, Seg};
use crate::sim::value::{Value, quoted_list};

/// The kinds of a follower table that overrides gave to one follower each (a kind used
/// by that follower alone): the errors of reading and building them are named by that
/// follower, as the override was written (`followers[3].dynamics`, not
/// `followers.kinds[2].dynamics`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OverrideNames {
    /// `(kind, follower)`: the kind numbered from 0, the follower 1..N.
    own: Vec<(usize, usize)>,
    /// The follower table stands for a list of `[[followers]]` tables (the Python API
    /// reads a long list as a table, marked [`super::AS_LIST`]): overrides and their
    /// errors treat it as that list.
    pub(super) list: bool,
}

impl OverrideNames {
    /// `e`, an error of reading or building the tree the overrides were applied to,
    /// named as the overrides were written.
    pub fn name(&self, e: SimError) -> SimError {
        match e {
            SimError::Config { field, message } => match self.follower(&field) {
                // The follower's own kind: the error is the follower's (not "follower
                // i: ..." as for a kind that followers share).
                Some((q, i, field)) => SimError::Config {
                    field,
                    message: message
                        .strip_prefix(&format!("follower {i}: "))
                        .unwrap_or(&message)
                        .replace(
                            &format!("kind {q} of {TABLE_LABEL}"),
                            &if self.list {
                                list_label(i)
                            } else {
                                format!("follower {i}")
                            },
                        ),
                },
                None => SimError::Config { field, message },
            },
            SimError::Expression {
                field,
                column,
                message,
            } => SimError::Expression {
                field: self.follower(&field).map_or(field, |(_, _, f)| f),
                column,
                message,
            },
            other => other,
        }
    }

    /// The kind, the follower and the follower's path of `field` when it is inside a
    /// kind of one follower (`followers.kinds[q]...`).
    fn follower(&self, field: &FieldPath) -> Option<(usize, usize, FieldPath)> {
        let [Seg::Key(f), Seg::Key(k), Seg::Index(q), rest @ ..] = field.segments() else {
            return None;
        };
        if f != "followers" || k != "kinds" {
            return None;
        }
        let &(_, i) = self.own.iter().find(|(kind, _)| kind == q)?;
        let mut path = FieldPath::root().key("followers").index(i);
        for seg in rest {
            path = match seg {
                Seg::Key(key) => path.key(key),
                Seg::Index(j) => path.index(*j),
            };
        }
        Some((*q, i, path))
    }

    /// Kind `q` is follower `i`'s own.
    fn own(&mut self, q: usize, i: usize) {
        self.forget(i, q);
        self.own.push((q, i));
    }

    /// Follower `i` and kind `q` are no longer one follower's own kind.
    fn forget(&mut self, i: usize, q: usize) {
        self.own.retain(|&(kind, f)| kind != q && f != i);
    }

    /// No kind is one follower's own any more (the followers were replaced).
    pub(super) fn clear(&mut self) {
        self.own.clear();
    }

    /// The followers were replaced as a whole: they are what the override gave.
    pub(super) fn replaced(&mut self) {
        self.own.clear();
        self.list = false;
    }
}

/// Sets `path`, `followers[i]` and what follows, of a tree whose followers are a
/// follower table, to `value`:
///
/// * `followers[i].x0`, `followers[i].offset` (a number for all m, or m numbers) and
///   one component `followers[i].x0[c]`: entries of the columns;
/// * `followers[i].kind`: the kind column;
/// * any other key of a follower, `dynamics`, `disturbance`, `trigger` and what is inside
///   them: set inside follower i's own kind as in any table (a table replaces a whole
///   trigger, unknown keys are the reader's to refuse); its own kind is its kind when no
///   other follower has it, otherwise a copy of it appended to `kinds`;
/// * `followers[i]`: a whole `[[followers]]` table, its x0 and offset in the columns,
///   the rest its own kind.
///
/// Errors name `path` as it is written.
pub(super) fn set_table_follower(
    tree: &mut Value,
    names: &mut OverrideNames,
    path: &FieldPath,
    value: Value,
) -> Result<(), SimError> {
    let [_, Seg::Index(i), rest @ ..] = path.segments() else {
        return Err(err(path, "an override of a follower needs its number"));
    };
    let m = dimension(tree);
    let Some(Value::Table(entries)) = tree.get_mut("followers") else {
        return Err(err(path, "the followers are not a table"));
    };
    let n = match entries.iter().find(|(k, _)| k == "kind").map(|(_, v)| v) {
        Some(Value::Indices(c)) => c.len(),
        Some(Value::List(c)) => c.len(),
        Some(Value::Floats(c)) => c.len(),
        _ => 0,
    };
    if *i == 0 || *i > n {
        return Err(no_follower(&path.prefix(2), *i, n));
    }
    let list = names.list;
    let one = One {
        path,
        i: *i,
        m,
        n,
        list,
    };
    let column = |c: &str| c == "x0" || c == "offset";
    match rest {
        [] => one.replace(entries, names, value),
        [Seg::Key(col)] if column(col) => one.set_column(entries, path, col, None, &value),
        [Seg::Key(col), Seg::Index(c)] if column(col) => {
            one.set_column(entries, path, col, Some(*c), &value)
        }
        [Seg::Key(col), ..] if list && !FOLLOWER_KEYS.contains(&col.as_str()) => Err(unknown_key(
            &path.prefix(3),
            col,
            &list_label(*i),
            FOLLOWER_KEYS,
        )),
        [Seg::Key(col)] if col == "kind" => {
            let k = to_u32(path, index(path, &value)?)?;
            one.kind_column(entries)?[one.i - 1] = k;
            names.forget(one.i, k as usize);
            Ok(())
        }
        [Seg::Key(col), ..] if KIND_KEYS.contains(&col.as_str()) => {
            let q = one.own_kind(entries, names)?;
            set_path(&mut one.kinds(entries)?[q], path, 2, value)
        }
        [Seg::Key(col), ..] if column(col) || col == "kind" => Err(err(
            path,
            format!(
                "cannot override {path}: followers[{i}].{col} of a follower table is set whole{}",
                if col == "kind" {
                    ""
                } else {
                    " or by component"
                }
            ),
        )),
        [Seg::Key(col), ..] => Err(unknown_key(
            &path.prefix(3),
            col,
            &format!("follower {i} of {TABLE_LABEL}"),
            &table_keys(),
        )),
        [Seg::Index(_), ..] if list => Err(err(
            &path.prefix(3),
            format!("cannot override {path}: followers[{i}] is a table, not a table or a list"),
        )),
        [Seg::Index(_), ..] => Err(err(
            path,
            format!(
                "cannot override {path}: follower {i} is a table, whose entries are named by a key ({})",
                quoted_list(&table_keys())
            ),
        )),
    }
}

/// The keys of one follower of a follower table: those of a `[[followers]]` table and
/// its `kind`.
fn table_keys() -> Vec<&'static str> {
    FOLLOWER_KEYS.iter().copied().chain(["kind"]).collect()
}

/// Follower `i` of a table of `n` followers of dimension `m`, overridden at `path`.
struct One<'p> {
    path: &'p FieldPath,
    i: usize,
    m: usize,
    n: usize,
    /// The table stands for a list ([`OverrideNames::list`]).
    list: bool,
}

impl One<'_> {
    /// What the follower is called in messages about its keys.
    fn label(&self) -> String {
        if self.list {
            list_label(self.i)
        } else {
            format!("follower {}", self.i)
        }
    }

    /// The table's `kind` column as integers (read as the reader reads it).
    fn kind_column<'e>(
        &self,
        entries: &'e mut [(String, Value)],
    ) -> Result<&'e mut Vec<u32>, SimError> {
        let all = FieldPath::root().key("followers");
        let Some((_, col)) = entries.iter_mut().find(|(k, _)| k == "kind") else {
            return Err(err(
                &all.key("kind"),
                "missing key 'kind' in the follower table",
            ));
        };
        if !matches!(col, Value::Indices(_)) {
            *col = Value::Indices(kind_column(col)?);
        }
        match col {
            Value::Indices(c) => Ok(c),
            _ => unreachable!("the kind column was just made integers"),
        }
    }

    /// The table's kinds.
    fn kinds<'e>(
        &self,
        entries: &'e mut [(String, Value)],
    ) -> Result<&'e mut Vec<Value>, SimError> {
        let at = FieldPath::root().key("followers").key("kinds");
        match entries.iter_mut().find(|(k, _)| k == "kinds") {
            Some((_, Value::List(kinds))) => Ok(kinds),
            Some((_, other)) => Err(err(
                &at,
                format!("expected a list of kinds, got {}", other.describe()),
            )),
            None => Err(err(&at, "missing key 'kinds' in the follower table")),
        }
    }

    /// The number of follower i's own kind: its kind when no other follower has it,
    /// otherwise a copy of it appended to the kinds and given to follower i.
    fn own_kind(
        &self,
        entries: &mut [(String, Value)],
        names: &mut OverrideNames,
    ) -> Result<usize, SimError> {
        let col = self.kind_column(entries)?;
        let q = col[self.i - 1] as usize;
        let shared = col
            .iter()
            .enumerate()
            .any(|(j, &k)| k as usize == q && j != self.i - 1);
        let kinds = self.kinds(entries)?;
        if q >= kinds.len() {
            return Err(FollowerTable::no_kind(self.i, q as u32, kinds.len()));
        }
        let own = if shared {
            let copy = kinds[q].clone();
            kinds.push(copy);
            let own = kinds.len() - 1;
            self.kind_column(entries)?[self.i - 1] = to_u32(self.path, own)?;
            own
        } else {
            q
        };
        names.own(own, self.i);
        Ok(own)
    }

    /// Follower i's entries of the column `col` (`x0` or `offset`) set to `value` (m
    /// numbers, or a number for all m), or its component `comp` to the number `value`;
    /// errors name `at`.
    fn set_column(
        &self,
        entries: &mut Vec<(String, Value)>,
        at: &FieldPath,
        col: &str,
        comp: Option<usize>,
        value: &Value,
    ) -> Result<(), SimError> {
        let (m, n) = (self.m, self.n);
        let (start, values) = match comp {
            Some(c) if c >= m => {
                return Err(err(at, format!("no entry {c} (the list has {m})")));
            }
            Some(c) => ((self.i - 1) * m + c, vec![number(at, value)?]),
            None => {
                // As the reader reads a follower's x0 and offset in a list.
                let values = vector(at, value, m, col == "offset")?;
                if values.len() != m && col == "x0" {
                    return Err(wrong_components(at, values.len(), m));
                }
                check_len(at.clone(), &values, m)?;
                ((self.i - 1) * m, values)
            }
        };
        let slot = match entries.iter().position(|(k, _)| k == col) {
            Some(slot) => slot,
            None => {
                entries.push((String::from(col), Value::Null));
                entries.len() - 1
            }
        };
        let column = &mut entries[slot].1;
        if !matches!(column, Value::Floats(c) if c.len() == n * m) {
            // Read as the reader reads it (a number for all, rows, missing ...), in full.
            let given = match &*column {
                Value::Null => None,
                v => Some(v),
            };
            let full = float_column(col, given, n, m)?;
            FollowerTable::check_length(col, &full, n, m)?;
            *column = Value::Floats(full);
        }
        let Value::Floats(c) = column else {
            unreachable!("the column was just made floats")
        };
        c[start..start + values.len()].copy_from_slice(&values);
        Ok(())
    }

    /// Follower i replaced by the `[[followers]]` table `value`: its x0 and offset set
    /// in the columns, its dynamics, disturbance and trigger its own kind.
    fn replace(
        &self,
        entries: &mut Vec<(String, Value)>,
        names: &mut OverrideNames,
        value: Value,
    ) -> Result<(), SimError> {
        let path = self.path;
        let Value::Table(fields) = value else {
            return Err(err(
                path,
                format!("{} must be a table, got {}", self.label(), value.describe()),
            ));
        };
        if let Some((k, _)) = fields
            .iter()
            .find(|(k, _)| !FOLLOWER_KEYS.contains(&k.as_str()))
        {
            return Err(unknown_key(&path.key(k), k, &self.label(), FOLLOWER_KEYS));
        }
        let get = |key: &str| fields.iter().find(|(k, _)| k == key).map(|(_, v)| v);
        let Some(x0) = get("x0") else {
            return Err(err(
                &path.key("x0"),
                format!("missing key 'x0' in {}", self.label()),
            ));
        };
        self.set_column(entries, &path.key("x0"), "x0", None, x0)?;
        let offset = match get("offset") {
            None | Some(Value::Null) => &Value::Float(DEFAULT_OFFSET),
            Some(v) => v,
        };
        self.set_column(entries, &path.key("offset"), "offset", None, offset)?;
        let kind = Value::Table(
            fields
                .iter()
                .filter(|(k, _)| KIND_KEYS.contains(&k.as_str()))
                .cloned()
                .collect(),
        );
        let q = self.own_kind(entries, names)?;
        self.kinds(entries)?[q] = kind;
        Ok(())
    }
}
