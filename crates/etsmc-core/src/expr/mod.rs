//! Expressions of scenario files: dynamics `f_i(t, x)`, disturbances `d(t)`, the leader's
//! velocity.
//!
//! Expressions are compiled once into an [`ExprSet`] and then evaluated many times without
//! allocating.
//!
//! # Grammar
//!
//! - numbers: `1`, `2.5`, `1e-4`, `.5`;
//! - the time `t`; the state `x` when the state dimension `m` is 1 (`x[0]` is accepted
//!   too), `x[j]` with a literal integer `0 <= j < m` otherwise;
//! - the constants `pi` and `e`, and named definitions;
//! - `+ - * /`, power `^` or `**` (right associative and tighter than unary minus:
//!   `-2^2 = -4`, `2^-1 = 0.5`, `2^3^2 = 512`), unary `-` and `+`, parentheses;
//! - the functions `sin cos tan asin acos atan sinh cosh tanh exp log sqrt cbrt abs sign
//!   floor ceil` of one argument and `atan2 min max pow` of two. `log` is the natural
//!   logarithm, `cbrt` the real cube root, `sign(0) = 0`, `pow(a, b) = a^b`. The
//!   elementary functions (trigonometric, hyperbolic, `exp`, `log`, `cbrt`, `pow`, `atan2`)
//!   are SLEEF's 1-ULP algorithms of [`math`], the same bits for every lane and SIMD level;
//!   `sqrt abs sign floor ceil min max` are the `f64` methods (`min`, `max` ignore a NaN
//!   operand). A power whose exponent is 2 is the product `a * a` (correctly rounded);
//!   a constant exponent 2 compiles to a multiplication.
//!
//! Whitespace is free. Nesting (parentheses, signs, exponents, calls) is limited to 200
//! levels.
//!
//! # Size limits
//!
//! Each source (an expression or a definition) is at most 1 MiB (1,048,576 bytes) and
//! 262,144 tokens, and each compiled program at most 65,536 operations once definitions
//! are inlined. The first two are checked while the source is read (the length before
//! anything else, the tokens as they are made), so an oversized expression is refused
//! in a time bounded by the limits, whatever its size; the error names the field, the
//! limit and the size.
//!
//! # Compilation
//!
//! Source is tokenized, parsed into a tree, and interned into a DAG shared by the whole
//! set, where structurally equal subtrees are one node and operations on constants are
//! folded. Every maximal subtree that depends on `t` only (and is not a constant) becomes a
//! *slot*: [`ExprSet::prepare`] computes all slots once per time, and expressions load
//! them, so `cos(2*pi*t)` used by many agents is computed once. Each expression becomes a
//! short instruction list run over a fixed-size stack. Several expressions, each at a
//! state of its own (the drifts of a run's few agents), can also be evaluated as one
//! [`Packed`] register program ([`ExprSet::pack`]; the slots at several times:
//! [`ExprSet::pack_times`]), whose calls of one elementary function go into one vector
//! call, with the same values.

use core::fmt;
use std::string::String;
use std::vec::Vec;

mod compile;
mod dag;
mod defs;
mod func;
mod lanes;
mod lexer;
mod limits;
pub mod math;
mod packed;
mod parser;
mod vm;

use compile::TimeValues;
use dag::ExprDag;
pub use func::functions;
pub use packed::Packed;
use vm::Instr;
pub use vm::Stack;

/// An error in the source of one field, with the column where it was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExprError {
    /// The field whose source is at fault, e.g. `"followers[2].dynamics[0]"` or
    /// `"definitions.u0"`.
    pub field: String,
    /// 1-based character position of the fault in the field's source. A fault that has no
    /// position in the source (a bad definition name, an expression too large once
    /// definitions are inlined) reports column 1.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} at column {}",
            self.field, self.message, self.column
        )
    }
}

impl std::error::Error for ExprError {}

/// A fault found in a source, before the field is known.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fault {
    /// 1-based character column.
    pub(crate) column: usize,
    /// What is wrong.
    pub(crate) message: String,
}

impl Fault {
    pub(crate) fn new(column: usize, message: String) -> Fault {
        Fault { column, message }
    }

    pub(crate) fn into_error(self, field: &str) -> ExprError {
        ExprError {
            field: field.into(),
            column: self.column,
            message: self.message,
        }
    }
}

/// The handle of an expression compiled into an [`ExprSet`] (valid for that set only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ExprId(pub u32);

/// One compiled expression.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Its program is `code[start..end]`.
    start: u32,
    end: u32,
    /// The program's stack depth ([`vm::max_depth`]), found once here for the lanes.
    depth: Option<u32>,
    /// Its root in the DAG (for [`ExprSet::pack`]).
    root: u32,
    time_only: bool,
    constant: Option<f64>,
}

/// A compiled collection of expressions sharing one table of time-only values (slots).
///
/// Use: [`add`](ExprSet::add) every expression, allocate `time_slots()` values, then at
/// each time `t` call [`prepare`](ExprSet::prepare) once and [`eval`](ExprSet::eval) as
/// often as needed. Adding an expression after slots were allocated may add slots.
#[derive(Clone, Debug)]
pub struct ExprSet {
    m: usize,
    dag: ExprDag,
    defs: defs::Definitions,
    slots: TimeValues,
    /// The programs of all expressions, back to back.
    code: Vec<Instr>,
    exprs: Vec<Entry>,
}

/// The names (`[A-Za-z_][A-Za-z0-9_]*`) `source` uses, in order of first use: its
/// variables, constants, functions and definitions (for messages that show the
/// definitions an expression uses). Empty for a source that does not tokenize.
pub(crate) fn names_in(source: &str) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for token in lexer::tokenize(source).unwrap_or_default() {
        if token.tok == lexer::Tok::Ident && !names.contains(&token.text) {
            names.push(token.text);
        }
    }
    names
}

impl ExprSet {
    /// `m` is the state dimension; `definitions` are (name, source) pairs; errors in a
    /// definition name the field `definitions.<name>`.
    ///
    /// Definitions may use `t`, `x` and each other in any order of declaration; a cycle is
    /// an error, and so is a name that is not `[A-Za-z_][A-Za-z0-9_]*`, that is declared
    /// twice, or that collides with `t`, `x`, `pi`, `e` or a function. Every definition is
    /// checked, used or not.
    ///
    /// # Errors
    ///
    /// The first fault found: a bad, reserved or duplicate name, a syntax or name error in
    /// a definition's source, or a cycle (reported at the reference that closes it, with
    /// the cycle in the message, e.g. `cyclic definitions: a -> b -> a`).
    pub fn new(m: usize, definitions: &[(String, String)]) -> Result<ExprSet, ExprError> {
        let mut dag = ExprDag::default();
        let defs = defs::build(m, definitions, &mut dag)?;
        Ok(ExprSet {
            m,
            dag,
            defs,
            slots: TimeValues::default(),
            code: Vec::new(),
            exprs: Vec::new(),
        })
    }

    /// Compile one expression; `field` names it in errors (e.g. `"followers[2].dynamics[0]"`).
    ///
    /// # Errors
    ///
    /// A fault in `source`, at its column: unexpected character or token, unexpected end,
    /// unbalanced parentheses or brackets, unknown name, wrong number of arguments, misuse
    /// of `x` for the state dimension, empty expression, nesting beyond 200 levels, a
    /// source above 1 MiB (at column 1) or above 262,144 tokens (at the first token over);
    /// or, at column 1, an expression too large once definitions are inlined. On error the set is
    /// unchanged (as far as [`time_slots`](ExprSet::time_slots) and the existing ids are
    /// concerned).
    pub fn add(&mut self, field: &str, source: &str) -> Result<ExprId, ExprError> {
        let scope = parser::Scope {
            m: self.m,
            defs: &self.defs.names,
        };
        let parsed = parser::parse(source, &scope).map_err(|f| f.into_error(field))?;
        let root = self.dag.lower(&parsed.nodes, parsed.root, &self.defs.roots);
        let constant = self.dag.constant(root);
        let time_only = self.dag.node(root).time_only;
        let code = match constant {
            Some(c) => std::vec![Instr::PushC(c)],
            None => {
                let mark = self.slots.mark();
                let compiled = if time_only {
                    self.slots.compile_time_only(&self.dag, root)
                } else {
                    self.slots.compile(&self.dag, root)
                };
                match compiled {
                    Ok(code) => code,
                    Err(message) => {
                        self.slots.rollback(mark);
                        return Err(ExprError {
                            field: field.into(),
                            column: 1,
                            message,
                        });
                    }
                }
            }
        };
        let start = self.code.len() as u32;
        self.code.extend_from_slice(&code);
        let id = ExprId(self.exprs.len() as u32);
        self.exprs.push(Entry {
            start,
            end: self.code.len() as u32,
            depth: vm::max_depth(&code).map(|d| d as u32),
            root,
            time_only,
            constant,
        });
        Ok(id)
    }

    /// After the last [`add`](ExprSet::add): lets every slot load the slots of its
    /// subtrees, also those created after it, so that a time-only term shared by several
    /// expressions (`exp(-t)` in a definition and in a follower's dynamics) is computed
    /// once per [`prepare`](ExprSet::prepare). Values are unchanged, bit for bit.
    ///
    /// # Errors
    ///
    /// None in practice: re-emitting a program that compiled before only shortens it.
    pub fn share_time_slots(&mut self) -> Result<(), ExprError> {
        self.slots.share(&self.dag).map_err(|message| ExprError {
            field: String::from("definitions"),
            column: 1,
            message,
        })
    }

    /// Number of slots needed by `prepare` (time-only subexpressions, deduplicated across
    /// all expressions of the set).
    pub fn time_slots(&self) -> usize {
        self.slots.len()
    }

    /// Evaluate every time-only subexpression of every expression at time t into `slots`
    /// (len == time_slots()). Called once per RK4 stage, shared by all agents.
    ///
    /// A shorter `slots` gets only its first values (a slot that reads a missing one reads
    /// NaN for it); extra values are left alone.
    pub fn prepare(&self, t: f64, slots: &mut [f64]) {
        self.slots.prepare(t, slots);
    }

    /// Evaluate expression `id` at (t, x) using the prepared slots. No allocation, no panic
    /// for any finite or non-finite input (NaN/inf propagate as IEEE says). x.len() == m.
    ///
    /// `slots` must have been filled by [`prepare`](ExprSet::prepare) at the same `t`.
    /// Misuse does not panic either: an unknown `id`, a missing `x[j]` or a missing slot
    /// reads as NaN.
    #[inline]
    pub fn eval(&self, id: ExprId, t: f64, x: &[f64], slots: &[f64]) -> f64 {
        self.program(id)
            .map_or(f64::NAN, |code| vm::run(code, t, x, slots))
    }

    /// The program of `id` (`None` for an unknown id).
    #[inline]
    fn program(&self, id: ExprId) -> Option<&[Instr]> {
        let e = self.exprs.get(id.0 as usize)?;
        Some(
            self.code
                .get(e.start as usize..e.end as usize)
                .unwrap_or(&[]),
        )
    }

    /// [`eval`](ExprSet::eval) on a caller's [`Stack`], which is set up once for many
    /// evaluations (same value, bit for bit). Inlined into the caller's loop.
    #[inline(always)]
    pub fn eval_on(&self, stack: &Stack, id: ExprId, t: f64, x: &[f64], slots: &[f64]) -> f64 {
        self.program(id)
            .map_or(f64::NAN, |code| stack.run(code, t, x, slots))
    }

    /// Evaluates expression `id` at time `t` for many states at once: state `l` is
    /// `xs[l m..(l + 1) m]` and its value goes to `out[l m + c]` (`m` is the set's state
    /// dimension; `out.len() / m` states are evaluated). Each value is bit-identical to
    /// [`eval`](ExprSet::eval) at that state; the instruction decoding is shared by the
    /// states. No allocation, no panic; missing values read as NaN.
    #[inline]
    pub fn eval_lanes(
        &self,
        id: ExprId,
        t: f64,
        xs: &[f64],
        slots: &[f64],
        out: &mut [f64],
        c: usize,
    ) {
        let depth = self.exprs.get(id.0 as usize).and_then(|e| e.depth);
        let code = self.program(id).unwrap_or(&[]);
        lanes::run_at_depth(
            code,
            depth.map(|d| d as usize),
            t,
            xs,
            self.m,
            slots,
            out,
            c,
        );
    }

    /// The expressions `outputs` as one program that evaluates them all, each at its own
    /// state, with the calls of each elementary function packed into vector calls
    /// ([`Packed`]): result `i` is expression `outputs[i].0` at the state
    /// `x[outputs[i].1..]`, bit for bit [`eval`](ExprSet::eval) of it there. Call after
    /// the last [`add`](ExprSet::add) (the program loads the slots of that moment).
    /// `None` for an unknown id or a set of expressions too large for one program.
    pub fn pack(&self, outputs: &[(ExprId, u32)]) -> Option<Packed> {
        let roots: Vec<(u32, u32)> = outputs
            .iter()
            .map(|&(id, off)| Some((self.exprs.get(id.0 as usize)?.root, off)))
            .collect::<Option<_>>()?;
        let slot_of = |node: u32| self.slots.slot_of(node);
        let leaves = packed::Leaves::States(&slot_of);
        Packed::compile(&self.dag, leaves, &roots, vm::Stack::new().single())
    }

    /// The slots of [`prepare`](ExprSet::prepare) at `times` times at once, as one
    /// [`Packed`] program: result `a * time_slots() + k` is slot `k` at the time `x[a]`,
    /// bit for bit what `prepare` at that time gives it. `None` for a set too large for
    /// one program.
    pub fn pack_times(&self, times: usize) -> Option<Packed> {
        let nodes = self.slots.nodes();
        let roots: Vec<(u32, u32)> = (0..times as u32)
            .flat_map(|a| nodes.iter().map(move |&node| (node, a)))
            .collect();
        Packed::compile(
            &self.dag,
            packed::Leaves::Times,
            &roots,
            vm::Stack::new().single(),
        )
    }

    /// true if expression `id` depends on t only (not on x) — then eval equals a slot value.
    ///
    /// Also true for constants (which have no slot: their value is
    /// [`constant`](ExprSet::constant)); false for an unknown `id`.
    pub fn is_time_only(&self, id: ExprId) -> bool {
        self.exprs.get(id.0 as usize).is_some_and(|e| e.time_only)
    }

    /// true if `id` is a constant (after folding).
    ///
    /// Returns the value, or `None` if the expression depends on `t` or `x` (or `id` is
    /// unknown).
    pub fn constant(&self, id: ExprId) -> Option<f64> {
        self.exprs.get(id.0 as usize).and_then(|e| e.constant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_add_leaves_no_slots_behind() {
        let mut set = ExprSet::new(1, &[]).unwrap();
        let a = set.add("a", "cos(t) * x").unwrap();
        assert_eq!(set.time_slots(), 1);
        assert!(set.add("b", "sin(t) + foo").is_err());
        assert_eq!(set.time_slots(), 1);
        let b = set.add("b", "x + cos(t)").unwrap();
        assert_eq!(set.time_slots(), 1);
        let mut slots = [0.0];
        set.prepare(1.0, &mut slots);
        assert_eq!(set.eval(a, 1.0, &[2.0], &slots), 1f64.cos() * 2.0);
        assert_eq!(set.eval(b, 1.0, &[2.0], &slots), 2.0 + 1f64.cos());
    }

    #[test]
    fn a_reused_stack_gives_the_values_of_fresh_ones() {
        let mut set = ExprSet::new(2, &[]).unwrap();
        // Depths 3, 1, 2 and 2 (leaves are folded into instructions, so depth needs
        // binary operations on both sides), one kept stack for all of them.
        let deep = "((x[0] + t) * (x[1] - t)) - ((x[0] * x[1]) / ((t - x[0]) + (x[1] * x[1])))";
        let two = "(x[0] + x[1]) * (x[0] - x[1])";
        let three = "((x[0] + t) * (x[1] - t)) / (sin(x[0]) * cos(t) - x[1])";
        let ids: Vec<ExprId> = [deep, "x[1]", two, three, deep, "3"]
            .iter()
            .map(|src| set.add("e", src).unwrap())
            .collect();
        let mut slots = std::vec![0.0; set.time_slots()];
        set.prepare(0.7, &mut slots);
        let stack = Stack::new();
        let depth = |id: ExprId| vm::max_depth(set.program(id).unwrap());
        assert_eq!(
            ids.iter().map(|&id| depth(id)).collect::<Vec<_>>(),
            [Some(3), Some(1), Some(2), Some(2), Some(3), Some(1)]
        );
        for x in [[0.5, -2.0], [3.0, 0.25], [f64::NAN, 1.0]] {
            for &id in ids.iter().chain(&[ExprId(99)]) {
                let (a, b) = (
                    set.eval(id, 0.7, &x, &slots),
                    set.eval_on(&stack, id, 0.7, &x, &slots),
                );
                assert_eq!(a.to_bits(), b.to_bits(), "{id:?} at {x:?}");
            }
        }
    }

    #[test]
    fn misuse_reads_nan() {
        let mut set = ExprSet::new(2, &[]).unwrap();
        let a = set.add("a", "x[1] + cos(t)").unwrap();
        assert!(set.eval(a, 0.0, &[1.0], &[1.0]).is_nan());
        assert!(set.eval(a, 0.0, &[1.0, 2.0], &[]).is_nan());
        assert!(set.eval(ExprId(9), 0.0, &[1.0, 2.0], &[1.0]).is_nan());
        assert!(!set.is_time_only(ExprId(9)));
        assert_eq!(set.constant(ExprId(9)), None);
        set.prepare(0.0, &mut []);
        let mut long = [7.0; 3];
        set.prepare(0.0, &mut long);
        assert_eq!(long, [1.0, 7.0, 7.0]);
    }
}
