//! The expression DAG: hash-consed nodes shared by every expression of a set.
//!
//! Interning a node looks it up by its kind (operation and operand ids), so two
//! structurally equal subtrees always get the same id: deduplication of time-only
//! subexpressions is then a lookup by id. Interning also folds constants (an operation on
//! constant operands becomes a constant, computed by the same code evaluation uses) and
//! records, per node, whether it depends on `t` only and how deep an evaluation stack it
//! needs. Operands are interned before the nodes using them, so ids are topologically
//! ordered.

use std::collections::HashMap;
use std::vec::Vec;

use super::func::{F1, F2};
use super::parser::Ast;

/// The operation of a node; operands are node ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kind {
    /// A constant, by its bits (so that the kind can be hashed).
    Const(u64),
    /// The time.
    T,
    /// A state component.
    X(u32),
    /// A one-argument operation.
    Un(F1, u32),
    /// A two-argument operation.
    Bin(F2, u32, u32),
}

/// A node and what is known about it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    /// The operation.
    pub(crate) kind: Kind,
    /// No `x` anywhere below.
    pub(crate) time_only: bool,
    /// Stack depth to evaluate it when every time-only subtree is one load (a slot).
    pub(crate) need_expr: u32,
    /// Stack depth to evaluate it with no slots at all.
    pub(crate) need_full: u32,
}

/// Stack depth a two-operand node needs, given whether each operand is a leaf (loaded by
/// the instruction itself) and each operand's own need. The deeper operand goes first.
pub(crate) fn need2(a_leaf: bool, b_leaf: bool, a: u32, b: u32) -> u32 {
    if b_leaf {
        a
    } else if a_leaf {
        b
    } else if a == b {
        a.saturating_add(1)
    } else {
        a.max(b)
    }
}

/// The hash-consed node table.
#[derive(Clone, Debug, Default)]
pub(crate) struct ExprDag {
    nodes: Vec<Node>,
    index: HashMap<Kind, u32>,
}

impl ExprDag {
    /// The node `id` (which must come from this graph).
    pub(crate) fn node(&self, id: u32) -> Node {
        self.nodes[id as usize]
    }

    /// The value of `id` if it is a constant.
    pub(crate) fn constant(&self, id: u32) -> Option<f64> {
        match self.nodes[id as usize].kind {
            Kind::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// `true` if `id` is loaded by an instruction directly when time-only subtrees are slots.
    pub(crate) fn is_leaf_expr(&self, id: u32) -> bool {
        let node = self.nodes[id as usize];
        node.time_only || matches!(node.kind, Kind::X(_))
    }

    /// `true` if `id` is loaded by an instruction directly when there are no slots.
    pub(crate) fn is_leaf_full(&self, id: u32) -> bool {
        matches!(
            self.nodes[id as usize].kind,
            Kind::Const(_) | Kind::T | Kind::X(_)
        )
    }

    /// Interns `kind`, folding it first if its operands are constants; `a ^ 2` becomes
    /// `a * a` (the bits of `pow(a, 2)`, [`math::pow`](super::math::pow)), one
    /// multiplication instead of a `pow` kernel.
    pub(crate) fn intern(&mut self, kind: Kind) -> u32 {
        let kind = match kind {
            Kind::Bin(F2::Pow, a, b) if self.constant(b) == Some(2.0) => Kind::Bin(F2::Mul, a, a),
            _ => kind,
        };
        let kind = match kind {
            Kind::Un(f, a) => match self.constant(a) {
                Some(va) => Kind::Const(f.apply(va).to_bits()),
                None => kind,
            },
            Kind::Bin(f, a, b) => match (self.constant(a), self.constant(b)) {
                (Some(va), Some(vb)) => Kind::Const(f.apply(va, vb).to_bits()),
                _ => kind,
            },
            _ => kind,
        };
        if let Some(&id) = self.index.get(&kind) {
            return id;
        }
        let (time_only, need_expr, need_full) = match kind {
            Kind::Const(_) | Kind::T => (true, 1, 1),
            Kind::X(_) => (false, 1, 1),
            Kind::Un(_, a) => {
                let a = self.nodes[a as usize];
                (a.time_only, a.need_expr, a.need_full)
            }
            Kind::Bin(_, a, b) => {
                let (na, nb) = (self.nodes[a as usize], self.nodes[b as usize]);
                let expr = need2(
                    self.is_leaf_expr(a),
                    self.is_leaf_expr(b),
                    na.need_expr,
                    nb.need_expr,
                );
                let full = need2(
                    self.is_leaf_full(a),
                    self.is_leaf_full(b),
                    na.need_full,
                    nb.need_full,
                );
                (na.time_only && nb.time_only, expr, full)
            }
        };
        let node = Node {
            kind,
            time_only,
            need_expr: if time_only { 1 } else { need_expr },
            need_full,
        };
        let id = self.nodes.len() as u32;
        self.nodes.push(node);
        self.index.insert(kind, id);
        id
    }

    /// Interns a parsed tree; `defs[d]` is the root of definition `d` (already interned).
    /// Returns the id of the tree's root.
    pub(crate) fn lower(&mut self, ast: &[Ast], root: u32, defs: &[Option<u32>]) -> u32 {
        let mut ids: Vec<u32> = Vec::with_capacity(ast.len());
        for node in ast {
            // Operands precede their users, so `ids` already holds them.
            let id = match *node {
                Ast::Const(v) => self.intern(Kind::Const(v.to_bits())),
                Ast::T => self.intern(Kind::T),
                Ast::X(j) => self.intern(Kind::X(j)),
                Ast::Def(d) => match defs.get(d as usize).copied().flatten() {
                    Some(id) => id,
                    None => self.intern(Kind::Const(f64::NAN.to_bits())),
                },
                Ast::Un(f, a) => self.intern(Kind::Un(f, ids[a as usize])),
                Ast::Bin(f, a, b) => self.intern(Kind::Bin(f, ids[a as usize], ids[b as usize])),
            };
            ids.push(id);
        }
        ids[root as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_subtrees_share_an_id() {
        let mut g = ExprDag::default();
        let t = g.intern(Kind::T);
        let two_pi = g.intern(Kind::Const((2.0 * core::f64::consts::PI).to_bits()));
        let a = g.intern(Kind::Bin(F2::Mul, two_pi, t));
        let b = g.intern(Kind::Bin(F2::Mul, two_pi, t));
        assert_eq!(a, b);
        let c = g.intern(Kind::Un(F1::Cos, a));
        assert_eq!(c, g.intern(Kind::Un(F1::Cos, b)));
        assert!(g.node(c).time_only);
        let x = g.intern(Kind::X(0));
        let s = g.intern(Kind::Bin(F2::Add, c, x));
        assert!(!g.node(s).time_only);
    }

    #[test]
    fn constants_fold() {
        let mut g = ExprDag::default();
        let two = g.intern(Kind::Const(2.0f64.to_bits()));
        let three = g.intern(Kind::Const(3.0f64.to_bits()));
        let p = g.intern(Kind::Bin(F2::Pow, two, three));
        assert_eq!(g.constant(p), Some(8.0));
        let n = g.intern(Kind::Un(F1::Neg, p));
        assert_eq!(g.constant(n), Some(-8.0));
    }

    #[test]
    fn a_square_is_a_product_of_the_one_node() {
        let mut g = ExprDag::default();
        let x = g.intern(Kind::X(0));
        let two = g.intern(Kind::Const(2.0f64.to_bits()));
        let three = g.intern(Kind::Const(3.0f64.to_bits()));
        let sq = g.intern(Kind::Bin(F2::Pow, x, two));
        assert_eq!(g.nodes[sq as usize].kind, Kind::Bin(F2::Mul, x, x));
        assert_eq!(sq, g.intern(Kind::Bin(F2::Mul, x, x)), "interned once");
        let cube = g.intern(Kind::Bin(F2::Pow, x, three));
        assert_eq!(g.nodes[cube as usize].kind, Kind::Bin(F2::Pow, x, three));
        // A constant base folds to the product's bits.
        let c = g.intern(Kind::Const(1.1f64.to_bits()));
        let folded = g.intern(Kind::Bin(F2::Pow, c, two));
        assert_eq!(
            g.constant(folded).map(f64::to_bits),
            Some((1.1f64 * 1.1).to_bits())
        );
    }

    #[test]
    fn need_grows_only_for_balanced_trees() {
        let mut g = ExprDag::default();
        let x = g.intern(Kind::X(0));
        let s = g.intern(Kind::Un(F1::Sin, x));
        assert_eq!(g.node(s).need_expr, 1);
        let c = g.intern(Kind::Un(F1::Cos, x));
        let sc = g.intern(Kind::Bin(F2::Mul, s, c));
        assert_eq!(g.node(sc).need_expr, 2);
        let sx = g.intern(Kind::Bin(F2::Mul, sc, x));
        assert_eq!(g.node(sx).need_expr, 2);
        let t = g.intern(Kind::T);
        let ct = g.intern(Kind::Un(F1::Cos, t));
        let mixed = g.intern(Kind::Bin(F2::Add, ct, s));
        assert_eq!(g.node(mixed).need_expr, 1);
        assert_eq!(g.node(mixed).need_full, 2);
    }
}
