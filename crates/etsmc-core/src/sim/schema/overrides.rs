//! Overrides (sweeps, `with_overrides`): a value set at a path of the scenario's tree,
//! which is then read again (docs/scenario.md, "Overrides and sweeps").

use std::format;
use std::string::String;

use super::follower_overrides::{OverrideNames, set_table_follower};
use super::set_path::{by_position, set_path};
use super::values::err;
use super::{AS_LIST, SECTIONS, SIMULATION_KEYS, read};
use crate::sim::desc::ScenarioDesc;
use crate::sim::error::SimError;
use crate::sim::path::{FieldPath, Seg};
use crate::sim::value::{Value, quoted};

/// Short names of the `[simulation]` keys accepted by [`Overridden::apply`] (`dt` for
/// `simulation.dt`), and the sections by their names.
fn canonical_override(path: FieldPath) -> FieldPath {
    match path.segments() {
        [Seg::Key(k), ..] if SIMULATION_KEYS.contains(&k.as_str()) => {
            FieldPath::root().key("simulation").join(&path)
        }
        _ => path,
    }
}

/// A scenario's tree with overrides applied to it ([`Overridden::apply`]), to be read
/// ([`Overridden::read`]) and built; the errors of both name the paths as the overrides
/// wrote them ([`OverrideNames`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Overridden {
    /// The tree, with the overrides applied so far.
    pub tree: Value,
    /// How the errors about what the overrides wrote are named.
    pub names: OverrideNames,
}

impl Overridden {
    /// `tree` with no override applied yet; a follower table marked [`AS_LIST`] (`true`)
    /// loses the mark and is overridden as the list it stands for.
    pub fn new(mut tree: Value) -> Self {
        let mut names = OverrideNames::default();
        if let Some(Value::Table(entries)) = tree.get_mut("followers") {
            let before = entries.len();
            entries.retain(|(k, v)| !(k == AS_LIST && *v == Value::Bool(true)));
            names.list = entries.len() < before;
        }
        Overridden { tree, names }
    }

    /// The tree, a follower table that stands for a list marked [`AS_LIST`] again: with
    /// no override applied, the tree as it was given, to be kept and read again.
    pub fn into_source(self) -> Value {
        let mut tree = self.tree;
        if self.names.list
            && let Some(Value::Table(entries)) = tree.get_mut("followers")
        {
            entries.push((String::from(AS_LIST), Value::Bool(true)));
        }
        tree
    }

    /// Sets `path` of the tree to `value`: a key of a table (added when missing, with
    /// the tables on the way), an entry of a list, a follower by its number 1..N, or any
    /// key of one follower of a follower table (its x0, offset and kind in the columns,
    /// any other key in a kind of its own; docs/scenario.md, "Overrides and sweeps"). A table
    /// replaces the whole table it is set to (a trigger with another rule, a whole
    /// `[controller]`). `dt`, `t_end`, `record_every`, `record`, `settle_tol` and the
    /// other `[simulation]` keys stand for `simulation.*`.
    pub fn apply(&mut self, path: &FieldPath, value: Value) -> Result<(), SimError> {
        let path = canonical_override(path.clone());
        if path.is_root() {
            return Err(err(&path, "an override needs a key"));
        }
        if let [Seg::Key(k), ..] = path.segments()
            && !SECTIONS.contains(&k.as_str())
        {
            return Err(err(
                &path.prefix(1),
                format!(
                    "unknown key {}: an override names a key of a table ({}, e.g. controller.K) or a [simulation] key by its short name ({})",
                    quoted(k),
                    SECTIONS.join(", "),
                    SIMULATION_KEYS.join(", ")
                ),
            ));
        }
        let table = matches!(self.tree.get("followers"), Some(Value::Table(_)));
        match path.segments() {
            // A table that stands for a list has the list's entries only.
            [Seg::Key(f), Seg::Key(k), ..] if f == "followers" && self.names.list => {
                let n = match self.tree.get("followers").and_then(|t| t.get("kind")) {
                    Some(Value::Indices(c)) => c.len(),
                    Some(Value::List(c)) => c.len(),
                    Some(Value::Floats(c)) => c.len(),
                    _ => 0,
                };
                return Err(by_position(&path, 1, k, &format!("a list of {n}")));
            }
            [Seg::Key(f), Seg::Index(_), ..] if f == "followers" && table => {
                return set_table_follower(&mut self.tree, &mut self.names, &path, value);
            }
            // The followers, their kinds or their kind column replaced: the kinds are
            // named as they are given from now on.
            [Seg::Key(f)] if f == "followers" => self.names.replaced(),
            [Seg::Key(f), Seg::Key(k), ..] if f == "followers" && (k == "kinds" || k == "kind") => {
                self.names.clear();
            }
            _ => {}
        }
        set_path(&mut self.tree, &path, 0, value)
    }

    /// The tree read ([`read`]), its errors named as the overrides wrote them; the
    /// errors of building the description are named by [`OverrideNames::name`].
    pub fn read(&self) -> Result<ScenarioDesc, SimError> {
        read(&self.tree).map_err(|e| self.names.name(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    fn t(entries: &[(&str, Value)]) -> Value {
        Value::table(entries.iter().cloned())
    }

    #[test]
    fn a_table_read_as_a_list_is_kept_with_its_mark() {
        let table = |mark: bool| {
            let mut entries = vec![
                ("kinds", Value::List(Vec::new())),
                ("kind", Value::Indices(vec![0, 0])),
            ];
            if mark {
                entries.push((AS_LIST, Value::Bool(true)));
            }
            t(&[("followers", Value::table(entries))])
        };
        let marked = Overridden::new(table(true));
        assert!(marked.names.list);
        assert_eq!(marked.tree, table(false));
        assert_eq!(marked.into_source(), table(true));
        let plain = Overridden::new(table(false));
        assert!(!plain.names.list);
        assert_eq!(plain.into_source(), table(false));
    }

    #[test]
    fn an_override_sets_a_key_and_a_table_replaces_a_table() {
        let mut tree = Overridden::new(t(&[(
            "trigger",
            t(&[
                ("rule", Value::Str("static".into())),
                ("c0", Value::Float(1.0)),
            ]),
        )]));
        tree.apply(&"trigger.c0".into(), Value::Float(2.0)).unwrap();
        assert_eq!(
            tree.tree.get("trigger").unwrap().get("c0"),
            Some(&Value::Float(2.0))
        );
        let periodic = t(&[
            ("rule", Value::Str("periodic".into())),
            ("h", Value::Float(0.1)),
        ]);
        tree.apply(&"trigger".into(), periodic.clone()).unwrap();
        assert_eq!(tree.tree.get("trigger"), Some(&periodic));
        tree.apply(&"dt".into(), Value::Float(0.5)).unwrap();
        assert_eq!(
            tree.tree.get("simulation").unwrap().get("dt"),
            Some(&Value::Float(0.5))
        );
    }
}
