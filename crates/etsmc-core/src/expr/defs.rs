//! Named definitions: name checks, parsing, ordering (with cycle detection) and interning.
//!
//! Definitions may refer to each other in any order of declaration. They are all parsed
//! first (every name is known), then sorted so that each comes after the definitions it
//! uses, then interned into the DAG in that order. A definition is thereby inlined
//! wherever it is used, at no cost: its root is one shared node.

use std::collections::HashMap;
use std::format;
use std::string::String;
use std::vec::Vec;

use super::ExprError;
use super::dag::ExprDag;
use super::func;
use super::parser::{Parsed, Scope, parse};

/// The definitions of a set, interned.
#[derive(Clone, Debug, Default)]
pub(crate) struct Definitions {
    /// Index of each definition by name.
    pub(crate) names: HashMap<String, u32>,
    /// DAG root of each definition (all `Some` once built).
    pub(crate) roots: Vec<Option<u32>>,
}

/// `true` if `name` matches `[A-Za-z_][A-Za-z0-9_]*`.
fn valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn field(name: &str) -> String {
    format!("definitions.{name}")
}

/// Checks, parses and interns `definitions` for state dimension `m`.
pub(crate) fn build(
    m: usize,
    definitions: &[(String, String)],
    dag: &mut ExprDag,
) -> Result<Definitions, ExprError> {
    let mut names = HashMap::new();
    for (i, (name, _)) in definitions.iter().enumerate() {
        let fault = |message: String| ExprError {
            field: field(name),
            column: 1,
            message,
        };
        if !valid_name(name) {
            return Err(fault(format!(
                "invalid definition name `{name}`: a name is a letter or `_` followed by letters, digits or `_`"
            )));
        }
        if func::is_reserved(name) {
            return Err(fault(format!(
                "definition name `{name}` collides with a built-in name"
            )));
        }
        if names.insert(name.clone(), i as u32).is_some() {
            return Err(fault(format!("duplicate definition `{name}`")));
        }
    }
    let scope = Scope { m, defs: &names };
    let parsed = definitions
        .iter()
        .map(|(name, source)| parse(source, &scope).map_err(|f| f.into_error(&field(name))))
        .collect::<Result<Vec<Parsed>, ExprError>>()?;
    let mut roots = std::vec![None; definitions.len()];
    for d in dependency_order(&parsed, definitions)? {
        let p = &parsed[d];
        roots[d] = Some(dag.lower(&p.nodes, p.root, &roots));
    }
    Ok(Definitions { names, roots })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    New,
    Open,
    Done,
}

/// The definitions in an order where each follows those it refers to, or the first cycle
/// found (reported at the reference closing it).
fn dependency_order(
    parsed: &[Parsed],
    definitions: &[(String, String)],
) -> Result<Vec<usize>, ExprError> {
    let n = parsed.len();
    let mut state = std::vec![State::New; n];
    let mut order = Vec::with_capacity(n);
    // Depth-first search with an explicit stack of (definition, next reference to follow).
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for start in 0..n {
        if state[start] != State::New {
            continue;
        }
        state[start] = State::Open;
        stack.push((start, 0));
        while let Some(top) = stack.last_mut() {
            let (d, next) = *top;
            let Some(&(r, column)) = parsed[d].refs.get(next) else {
                state[d] = State::Done;
                order.push(d);
                stack.pop();
                continue;
            };
            top.1 += 1;
            let r = r as usize;
            match state[r] {
                State::New => {
                    state[r] = State::Open;
                    stack.push((r, 0));
                }
                State::Open => {
                    let from = stack.iter().position(|&(s, _)| s == r).unwrap_or(0);
                    let mut path: Vec<&str> = stack[from..]
                        .iter()
                        .map(|&(s, _)| definitions[s].0.as_str())
                        .collect();
                    path.push(definitions[r].0.as_str());
                    return Err(ExprError {
                        field: field(&definitions[d].0),
                        column,
                        message: format!("cyclic definitions: {}", path.join(" -> ")),
                    });
                }
                State::Done => {}
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defs(list: &[(&str, &str)]) -> Vec<(String, String)> {
        list.iter()
            .map(|&(n, s)| (String::from(n), String::from(s)))
            .collect()
    }

    #[test]
    fn names() {
        assert!(valid_name("u0") && valid_name("_a1") && valid_name("Abc_9"));
        assert!(!valid_name("") && !valid_name("1a") && !valid_name("a-b") && !valid_name("é"));
    }

    #[test]
    fn any_declaration_order() {
        let mut g = ExprDag::default();
        let d = build(
            1,
            &defs(&[("a", "b + 1"), ("b", "c * 2"), ("c", "3")]),
            &mut g,
        )
        .unwrap();
        let a = d.roots[0].unwrap();
        assert_eq!(g.constant(a), Some(7.0));
    }

    #[test]
    fn cycles_are_named() {
        let mut g = ExprDag::default();
        let list = defs(&[("k", "1"), ("a", "k + b"), ("b", "2*c"), ("c", "sin(a)")]);
        let err = build(1, &list, &mut g).unwrap_err();
        assert_eq!(err.field, "definitions.c");
        assert_eq!(err.column, 5);
        assert_eq!(err.message, "cyclic definitions: a -> b -> c -> a");
        let err = build(1, &defs(&[("a", "1 + a")]), &mut g).unwrap_err();
        assert_eq!((err.field.as_str(), err.column), ("definitions.a", 5));
        assert_eq!(err.message, "cyclic definitions: a -> a");
    }
}
