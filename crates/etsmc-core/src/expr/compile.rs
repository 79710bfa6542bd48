//! Compilation: hoisting time-only subtrees into the shared slot table, and emitting the
//! flat instruction lists.
//!
//! An expression is emitted by walking its DAG from the root with an explicit work list
//! (no recursion, whatever the depth). In an expression, every maximal time-only subtree
//! that is not a constant and not bare `t` becomes one slot load (a wholly time-only
//! expression, even `t`, is one slot). The slot for a node is
//! created the first time any expression of the set meets it, keyed by node id; since
//! equal subtrees share an id, `cos(2*pi*t)` used by many expressions is one slot. A slot's
//! own program is emitted the same way, except that it loads the slots that already exist
//! for its subtrees instead of recomputing them; [`TimeValues::share`] re-emits every slot
//! program once all are known, so that it also loads slots created after it. Slots are
//! evaluated in node-id order (a subtree is interned before the trees that contain it),
//! so one pass fills the table, each slot after those it reads.
//!
//! Leaf operands are folded into the instruction that uses them. Of two non-leaf
//! operands the one needing the deeper stack is evaluated first (with a reversed
//! instruction when that is the right one), which keeps the stack depth logarithmic in the
//! size of the expression; the depth is checked against the stack size anyway.

use std::collections::HashMap;
use std::format;
use std::string::String;
use std::vec::Vec;

use super::dag::{ExprDag, Kind};
use super::limits::MAX_CODE;
use super::vm::{self, Instr, Operand, STACK};

/// What is being compiled.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ctx {
    /// An expression: time-only subtrees are slots.
    Expr,
    /// The program of the slot for this node: existing slots are reused.
    Slot(u32),
}

/// The shared table of time-only values ("slots") and the programs computing them.
#[derive(Clone, Debug, Default)]
pub(crate) struct TimeValues {
    /// Slot of each hoisted node.
    of: HashMap<u32, u32>,
    /// The programs of all slots, back to back.
    code: Vec<Instr>,
    /// `code[start..end]` of each slot, in creation order.
    ranges: Vec<(u32, u32)>,
    /// The slots in evaluation order: every slot after the slots its program loads.
    order: Vec<u32>,
}

/// The state of a [`TimeValues`] to go back to if a compilation fails.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mark {
    slots: usize,
    code: usize,
}

enum Work {
    Visit(u32),
    Emit(Instr),
}

impl TimeValues {
    /// Number of slots.
    pub(crate) fn len(&self) -> usize {
        self.ranges.len()
    }

    /// The slot of time-only node `id`, if it has one.
    pub(crate) fn slot_of(&self, id: u32) -> Option<u32> {
        self.of.get(&id).copied()
    }

    /// The node of every slot, in slot order.
    pub(crate) fn nodes(&self) -> Vec<u32> {
        let mut nodes = std::vec![0; self.ranges.len()];
        for (&node, &k) in &self.of {
            nodes[k as usize] = node;
        }
        nodes
    }

    /// Remembers the current state.
    pub(crate) fn mark(&self) -> Mark {
        Mark {
            slots: self.ranges.len(),
            code: self.code.len(),
        }
    }

    /// Forgets every slot created since `mark`.
    pub(crate) fn rollback(&mut self, mark: Mark) {
        self.ranges.truncate(mark.slots);
        self.code.truncate(mark.code);
        self.of.retain(|_, k| (*k as usize) < mark.slots);
        self.order.retain(|&k| (k as usize) < mark.slots);
    }

    /// Computes every slot at time `t` into `out`. Slots beyond `out.len()` are skipped,
    /// and a slot that loads one of them reads NaN for it.
    pub(crate) fn prepare(&self, t: f64, out: &mut [f64]) {
        let stack = vm::Stack::new();
        for &k in &self.order {
            if k as usize >= out.len() {
                continue;
            }
            let Some(&(start, end)) = self.ranges.get(k as usize) else {
                continue;
            };
            let code = self.code.get(start as usize..end as usize).unwrap_or(&[]);
            let value = stack.run(code, t, &[], out);
            out[k as usize] = value;
        }
    }

    /// Re-emits every slot's program so that it loads the slots of its subtrees, also
    /// those created after it (`exp(-t)` inside an earlier `2/(1 + exp(-t))`), and
    /// orders the evaluation by node id: a subtree is interned before the trees that
    /// contain it, so every slot comes after the slots it loads. A loaded slot holds
    /// exactly what the inline code computed, so values do not change; repeated work goes.
    pub(crate) fn share(&mut self, dag: &ExprDag) -> Result<(), String> {
        let mut by_node: Vec<(u32, u32)> = self.of.iter().map(|(&n, &k)| (n, k)).collect();
        by_node.sort_unstable();
        let mut code = Vec::with_capacity(self.code.len());
        let mut ranges = std::vec![(0, 0); self.ranges.len()];
        let mut order = Vec::with_capacity(by_node.len());
        for (node, k) in by_node {
            let program = self.emit(dag, node, Ctx::Slot(node))?;
            let start = code.len() as u32;
            code.extend_from_slice(&program);
            ranges[k as usize] = (start, code.len() as u32);
            order.push(k);
        }
        self.code = code;
        self.ranges = ranges;
        self.order = order;
        Ok(())
    }

    /// Compiles the expression rooted at `root`, creating the slots it needs.
    pub(crate) fn compile(&mut self, dag: &ExprDag, root: u32) -> Result<Vec<Instr>, String> {
        self.emit(dag, root, Ctx::Expr)
    }

    /// Compiles the time-only expression rooted at `root` as one load of its slot (even a
    /// bare `t`, so that every time-only expression's value is a slot value).
    pub(crate) fn compile_time_only(
        &mut self,
        dag: &ExprDag,
        root: u32,
    ) -> Result<Vec<Instr>, String> {
        Ok(std::vec![Instr::PushS(self.slot(dag, root)?)])
    }

    /// The slot of time-only node `id`, created (with its program) if needed.
    fn slot(&mut self, dag: &ExprDag, id: u32) -> Result<u32, String> {
        if let Some(&k) = self.of.get(&id) {
            return Ok(k);
        }
        let code = self.emit(dag, id, Ctx::Slot(id))?;
        let k = self.ranges.len() as u32;
        let start = self.code.len() as u32;
        self.code.extend_from_slice(&code);
        self.ranges.push((start, self.code.len() as u32));
        self.of.insert(id, k);
        self.order.push(k);
        Ok(k)
    }

    /// The operand loading node `id` in `ctx`, if it is a leaf there.
    fn leaf(&mut self, dag: &ExprDag, id: u32, ctx: Ctx) -> Result<Option<Operand>, String> {
        let node = dag.node(id);
        Ok(match node.kind {
            Kind::Const(bits) => Some(Operand::Const(f64::from_bits(bits))),
            Kind::T => Some(Operand::T),
            Kind::X(j) => Some(Operand::X(j)),
            Kind::Un(..) | Kind::Bin(..) => match ctx {
                Ctx::Expr if node.time_only => Some(Operand::Slot(self.slot(dag, id)?)),
                Ctx::Slot(root) if id != root => self.of.get(&id).map(|&k| Operand::Slot(k)),
                _ => None,
            },
        })
    }

    /// Stack needs of `id` in `ctx` (for choosing which operand goes first).
    fn need(dag: &ExprDag, id: u32, ctx: Ctx) -> u32 {
        let node = dag.node(id);
        match ctx {
            Ctx::Expr => node.need_expr,
            Ctx::Slot(_) => node.need_full,
        }
    }

    fn emit(&mut self, dag: &ExprDag, root: u32, ctx: Ctx) -> Result<Vec<Instr>, String> {
        let mut work = std::vec![Work::Visit(root)];
        let mut code = Vec::new();
        while let Some(item) = work.pop() {
            let id = match item {
                Work::Emit(ins) => {
                    code.push(ins);
                    continue;
                }
                Work::Visit(id) => id,
            };
            if code.len() + work.len() > 2 * MAX_CODE {
                return Err(too_large());
            }
            if let Some(op) = self.leaf(dag, id, ctx)? {
                code.push(Instr::push(op));
                continue;
            }
            match dag.node(id).kind {
                Kind::Un(f, a) => {
                    work.push(Work::Emit(Instr::un(f)));
                    work.push(Work::Visit(a));
                }
                Kind::Bin(f, a, b) => {
                    if let Some(right) = self.leaf(dag, b, ctx)? {
                        work.push(Work::Emit(Instr::leaf_r(f, right)));
                        work.push(Work::Visit(a));
                    } else if let Some(left) = self.leaf(dag, a, ctx)? {
                        work.push(Work::Emit(Instr::leaf_l(f, left)));
                        work.push(Work::Visit(b));
                    } else if Self::need(dag, b, ctx) > Self::need(dag, a, ctx) {
                        work.push(Work::Emit(Instr::bin_rev(f)));
                        work.push(Work::Visit(a));
                        work.push(Work::Visit(b));
                    } else {
                        work.push(Work::Emit(Instr::bin(f)));
                        work.push(Work::Visit(b));
                        work.push(Work::Visit(a));
                    }
                }
                // Leaves were handled above.
                Kind::Const(_) | Kind::T | Kind::X(_) => {
                    return Err("internal error: unhandled leaf".into());
                }
            }
        }
        if code.len() > MAX_CODE {
            return Err(too_large());
        }
        match vm::max_depth(&code) {
            Some(depth) if depth <= STACK => Ok(code),
            Some(depth) => Err(format!(
                "expression needs an evaluation stack of depth {depth} (limit {STACK})"
            )),
            None => Err("internal error: malformed program".into()),
        }
    }
}

fn too_large() -> String {
    format!("expression too large: more than {MAX_CODE} operations after inlining definitions")
}

#[cfg(test)]
mod tests {
    use super::super::func::{F1, F2};
    use super::*;

    #[test]
    fn shared_subtrees_are_one_slot_and_slots_reuse_slots() {
        let mut g = ExprDag::default();
        let mut s = TimeValues::default();
        let t = g.intern(Kind::T);
        let x = g.intern(Kind::X(0));
        let cos_t = g.intern(Kind::Un(F1::Cos, t));
        let e1 = g.intern(Kind::Bin(F2::Mul, cos_t, x));
        let e2 = g.intern(Kind::Bin(F2::Add, x, cos_t));
        let c1 = s.compile(&g, e1).unwrap();
        let c2 = s.compile(&g, e2).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(c1, [Instr::PushS(0), Instr::MulX(0)]);
        assert_eq!(c2, [Instr::PushX(0), Instr::AddS(0)]);
        // cos(t)^3 * x reuses slot 0 inside the program of slot 1.
        let three = g.intern(Kind::Const(3.0f64.to_bits()));
        let sq = g.intern(Kind::Bin(F2::Pow, cos_t, three));
        let e3 = g.intern(Kind::Bin(F2::Mul, sq, x));
        s.compile(&g, e3).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(
            &s.code[2..],
            [Instr::PushS(0), Instr::LeafR(F2::Pow, Operand::Const(3.0))]
        );
        let mut out = [0.0; 2];
        s.prepare(0.5, &mut out);
        let c = crate::expr::math::cos(0.5);
        assert_eq!(out, [c, crate::expr::math::pow(c, 3.0)]);
        let mark = Mark { slots: 1, code: 2 };
        s.rollback(mark);
        assert_eq!(s.len(), 1);
        assert_eq!(s.of.len(), 1);
    }

    #[test]
    fn share_lets_an_earlier_slot_load_a_later_one() {
        let mut g = ExprDag::default();
        let mut s = TimeValues::default();
        let t = g.intern(Kind::T);
        let x = g.intern(Kind::X(0));
        let minus_t = g.intern(Kind::Un(F1::Neg, t));
        let e = g.intern(Kind::Un(F1::Exp, minus_t));
        let one = g.intern(Kind::Const(1.0f64.to_bits()));
        let two = g.intern(Kind::Const(2.0f64.to_bits()));
        let den = g.intern(Kind::Bin(F2::Add, one, e));
        let u = g.intern(Kind::Bin(F2::Div, two, den));
        // 2/(1 + exp(-t)) * x first (slot 0 computes exp inline), then exp(-t) + x.
        let (e1, e2) = (
            g.intern(Kind::Bin(F2::Mul, u, x)),
            g.intern(Kind::Bin(F2::Add, e, x)),
        );
        s.compile(&g, e1).unwrap();
        s.compile(&g, e2).unwrap();
        assert_eq!(s.len(), 2);
        let exps = |s: &TimeValues| s.code.iter().filter(|i| **i == Instr::un(F1::Exp)).count();
        assert_eq!(exps(&s), 2);
        let mut before = [0.0; 2];
        s.prepare(0.7, &mut before);
        s.share(&g).unwrap();
        assert_eq!(exps(&s), 1);
        assert_eq!(s.order, [1, 0]);
        let mut after = [0.0; 2];
        s.prepare(0.7, &mut after);
        assert_eq!(before.map(f64::to_bits), after.map(f64::to_bits));
        assert_eq!(after[1], (-0.7f64).exp());
        assert_eq!(after[0], 2.0 / (1.0 + (-0.7f64).exp()));
        // A slot made after sharing, and a rollback of it, keep the order consistent.
        let mark = s.mark();
        let cos_t = g.intern(Kind::Un(F1::Cos, t));
        let e3 = g.intern(Kind::Bin(F2::Mul, cos_t, x));
        s.compile(&g, e3).unwrap();
        assert_eq!(s.order, [1, 0, 2]);
        s.rollback(mark);
        assert_eq!(s.order, [1, 0]);
    }
}
