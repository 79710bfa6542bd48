//! `[graph]`: the pinning gains, and the links among followers as a dense adjacency
//! matrix (a list of rows) or an edge list (`[i, j, a_ij]` triples or the columns
//! `{i, j, w}`), followers numbered 1..N; read, and written out in the canonical form
//! ([`super::canonical`]).

use std::format;
use std::vec;
use std::vec::Vec;

use super::values::{Table, err, index, list, number, numbers, wrong};
use super::{EDGE_COLUMNS, GRAPH_KEYS};
use crate::sim::desc::ScenarioDesc;
use crate::sim::error::SimError;
use crate::sim::graph::Graph;
use crate::sim::path::FieldPath;
use crate::sim::value::Value;

/// What `[graph]` says: the pinning gains and the links among followers, as a dense
/// matrix, an edge list, or neither (no links).
pub(super) struct Links {
    pub(super) pinning: Vec<f64>,
    pub(super) adjacency: Option<Vec<f64>>,
    pub(super) edges: Option<Vec<(usize, usize, f64)>>,
}

/// `[graph]`.
pub(super) fn graph(v: &Value) -> Result<Links, SimError> {
    let graph = Table::section(v, "graph", GRAPH_KEYS)?;
    let pinning_path = graph.at("pinning");
    let pinning = list::<f64>(&pinning_path, graph.req("pinning", "[graph]")?, |k| {
        pinning_path.index(k)
    })?;
    let (adjacency, edges) = match (graph.opt("adjacency"), graph.opt("edges")) {
        (Some(_), Some(_)) => {
            return Err(err(&graph.path, "give either adjacency or edges, not both"));
        }
        (Some(a), None) => (Some(adjacency(&graph.at("adjacency"), a)?), None),
        (None, Some(e)) => (None, Some(edges(&graph.at("edges"), e)?)),
        (None, None) => (None, None),
    };
    Ok(Links {
        pinning,
        adjacency,
        edges,
    })
}

/// `[graph]` written out: the adjacency as a list of rows, the edges as `[i, j, a_ij]`
/// triples or (`edge_columns`: they were given so) as the columns `{i, j, w}`; the
/// pinning gains as a float column with edge columns or a follower table, else as a
/// list.
pub(super) fn write_graph(d: &ScenarioDesc, edge_columns: bool) -> Value {
    let mut graph = Vec::with_capacity(2);
    if let Some(a) = &d.adjacency {
        let n = d.pinning.len().max(1);
        graph.push(("adjacency", Value::List(a.chunks(n).map(numbers).collect())));
    }
    if let Some(e) = &d.edges {
        let ends = |end: fn(&(usize, usize, f64)) -> usize| {
            e.iter()
                .map(|x| u32::try_from(end(x)).unwrap_or(u32::MAX))
                .collect()
        };
        let edges = if edge_columns {
            Value::table([
                ("i", Value::Indices(ends(|x| x.0))),
                ("j", Value::Indices(ends(|x| x.1))),
                ("w", Value::Floats(e.iter().map(|x| x.2).collect())),
            ])
        } else {
            let int = |i: usize| Value::Int(i64::try_from(i).unwrap_or(i64::MAX));
            Value::List(
                e.iter()
                    .map(|&(i, j, w)| Value::List(vec![int(i), int(j), Value::Float(w)]))
                    .collect(),
            )
        };
        graph.push(("edges", edges));
    }
    let pinning = if edge_columns || d.follower_table.is_some() {
        Value::Floats(d.pinning.clone())
    } else {
        numbers(&d.pinning)
    };
    graph.push(("pinning", pinning));
    Value::table(graph)
}

/// Row-major N x N from a list of rows.
fn adjacency(path: &FieldPath, v: &Value) -> Result<Vec<f64>, SimError> {
    let Value::List(rows) = v else {
        return Err(wrong(path, "a list of rows (lists of numbers)", v));
    };
    let n = rows.len();
    let mut out = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        let rp = path.index(i);
        let r = list::<f64>(&rp, row, |j| rp.index(j))?;
        if r.len() != n {
            return Err(err(
                &rp,
                format!("every row needs {n} entries (N x N), got {}", r.len()),
            ));
        }
        out.extend(r);
    }
    Ok(out)
}

/// `[[i, j, a_ij], ...]` (followers 1..N), or the columns `{i, j, w}`.
fn edges(path: &FieldPath, v: &Value) -> Result<Vec<(usize, usize, f64)>, SimError> {
    if let Value::Table(_) = v {
        let c = columns(path, v)?;
        return Ok(c
            .i
            .iter()
            .zip(&c.j)
            .zip(&c.w)
            .map(|((&i, &j), &w)| (i as usize, j as usize, w))
            .collect());
    }
    let Value::List(items) = v else {
        return Err(wrong(path, "a list of [i, j, a_ij]", v));
    };
    let mut out = Vec::with_capacity(items.len());
    for (k, e) in items.iter().enumerate() {
        let ep = path.index(k);
        let row: Vec<Value>;
        let triple = match e {
            Value::Floats(c) if c.len() == 3 => {
                row = c.iter().map(|&x| Value::Float(x)).collect();
                &row
            }
            Value::List(p) if p.len() == 3 => p,
            Value::List(p) => {
                return Err(err(
                    &ep,
                    format!("expected [i, j, a_ij], got {} values", p.len()),
                ));
            }
            _ => return Err(wrong(&ep, "an [i, j, a_ij] triple", e)),
        };
        let (i, j) = (
            index(&ep.index(0), &triple[0])?,
            index(&ep.index(1), &triple[1])?,
        );
        numbered_from_one(&ep, i, j)?;
        out.push((i, j, number(&ep.index(2), &triple[2])?));
    }
    Ok(out)
}

/// Edge columns: the receivers `i` and senders `j` (followers 1..N) and the weights `w`
/// of the edges, one per row.
pub struct EdgeColumns {
    /// Receivers (1..N).
    pub i: Vec<u32>,
    /// Senders (1..N).
    pub j: Vec<u32>,
    /// Weights `a_ij`.
    pub w: Vec<f64>,
}

/// The columns `{i, j, w}` at `path` (`graph.edges`): integers and numbers of one
/// length, follower numbers from 1 (that they are at most N is the graph's to check,
/// which knows N).
fn columns(path: &FieldPath, v: &Value) -> Result<EdgeColumns, SimError> {
    let t = Table::open(v, path.clone(), "the edge columns", EDGE_COLUMNS)?;
    let label = "the edge columns";
    // Entry k of column c is named `graph.edges.c[k]`; edge k as a whole `graph.edges[k]`.
    let column = |c: &str| {
        let at = t.at(c);
        move |k: usize| at.index(k)
    };
    let i = list::<u32>(&t.at("i"), t.req("i", label)?, column("i"))?;
    let j = list::<u32>(&t.at("j"), t.req("j", label)?, column("j"))?;
    let w = list::<f64>(&t.at("w"), t.req("w", label)?, column("w"))?;
    if i.len() != j.len() || i.len() != w.len() {
        return Err(err(
            path,
            format!(
                "the columns i, j, w need equal lengths, got {}, {}, {}",
                i.len(),
                j.len(),
                w.len()
            ),
        ));
    }
    for (k, (&a, &b)) in i.iter().zip(&j).enumerate() {
        numbered_from_one(&path.index(k), a as usize, b as usize)?;
    }
    Ok(EdgeColumns { i, j, w })
}

/// Followers are numbered from 1: a 0 is refused where the edge is read (0-based
/// indices), before N is known.
fn numbered_from_one(edge: &FieldPath, i: usize, j: usize) -> Result<(), SimError> {
    let (who, at) = match (i, j) {
        (0, _) => ("i", i),
        (_, 0) => ("j", j),
        _ => return Ok(()),
    };
    Err(err(
        edge,
        format!(
            "follower numbers are 1..N (numbered from 1: 0-based indices? add 1), got {who} = {at}"
        ),
    ))
}

/// The edge columns `{i, j, w}` of `[graph]` (`graph.edges`), read and checked as the
/// scenario's reader does: for the Python class of the columns, which holds them apart
/// from a graph.
pub fn edge_columns(v: &Value) -> Result<EdgeColumns, SimError> {
    columns(&FieldPath::root().key("graph").key("edges"), v)
}

/// `[graph]` read and checked as the scenario's reader does (types, shapes, follower
/// numbers from 1); the weights, the numbers up to N and the links themselves are the
/// graph's to check ([`Graph`]).
pub fn check_graph(v: &Value) -> Result<(), SimError> {
    graph(v).map(|_| ())
}

/// The graph of `[graph]` alone, N its number of pinning gains: read and built with
/// every check of a scenario's graph but reachability.
pub fn graph_of(v: &Value) -> Result<Graph, SimError> {
    let l = graph(v)?;
    Graph::from_links(
        l.pinning.len(),
        l.adjacency.as_deref(),
        l.edges.as_deref(),
        &l.pinning,
    )
}
