//! Several expressions, each at a state of its own, evaluated as one register program
//! whose elementary functions are packed into vector calls (benchmarks/README.md, "The
//! agents of one run as one packed program").
//!
//! The expressions' trees are joined into one DAG of *instances*: a node of the set's
//! DAG at one state (`sin(x)` of agent 2), or, for a time-only node, at none (it is one
//! leaf for all: a constant, `t` or a prepared slot). Equal instances are one, so a
//! subtree used twice at one state is computed once. Every instance is one register
//! and every operation one instruction, decoded once for all the expressions.
//!
//! The calls of one elementary function whose arguments are ready at the same point go
//! into one kernel call over up to [`PACK`] lanes (the five `sin(x_i)` of five agents in
//! two AVX2 vectors instead of five). Each call gets a *wave*: it must come after the
//! waves of the calls below it, and the waves are chosen so that calls of one function
//! share as few waves as possible: wave by wave, the calls of a function that are ready
//! wait while none of them has to go (none is on the longest chain of calls above it
//! that still fits in the waves left), and go together when one does.
//!
//! Every instance performs the operation the stack evaluator ([`vm`](super::vm)) applies
//! to its node, on the same operand values, and the kernels compute each lane from its
//! own argument only ([`math`](super::math)), so each result is bit-identical to the
//! expression evaluated alone at its state (a NaN is a NaN: its payload, which IEEE and
//! Rust leave open, may differ).

use std::collections::HashMap;
use std::vec::Vec;

use super::dag::{ExprDag, Kind};
use super::func::{F1, F2};
use super::math::{Binary, PACK, Single, Unary};

/// Registers of a program (a power of two: indices are masked to it, so no program
/// indexes out of bounds); a set of expressions needing more is not packed.
const REGS: usize = 256;

/// One instruction; the numbers are registers (`dst`, then the operands).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    /// `r[d] = r[a] + r[b]`.
    Add(u16, u16, u16),
    /// `r[d] = r[a] - r[b]`.
    Sub(u16, u16, u16),
    /// `r[d] = r[a] * r[b]`.
    Mul(u16, u16, u16),
    /// `r[d] = r[a] / r[b]`.
    Div(u16, u16, u16),
    /// `r[d] = f(r[a])`, `f` one IEEE operation ([`F1::exact`]).
    Un(F1, u16, u16),
    /// `r[d] = f(r[a], r[b])`, `f` one IEEE operation ([`F2::exact`]).
    Bin(F2, u16, u16, u16),
    /// `r[d] = f(r[a])`, an elementary function of a call of one lane (no packing).
    Elem1(Unary, u16, u16),
    /// `r[d] = f(r[a], r[b])`, the same for a function of two arguments.
    Elem21(Binary, u16, u16, u16),
    /// One kernel call of `f` on the registers `unary[start..start + n]` (argument,
    /// result), `n <= PACK`.
    Elem(Unary, u16, u8),
    /// One kernel call of `f` on `binary[start..start + n]` (arguments, result).
    Elem2(Binary, u16, u8),
}

/// The expressions of `Packed::compile` as one program.
#[derive(Clone, Debug)]
pub struct Packed {
    single: Single,
    /// `r[0..]`: the constants, then `t`, then the slots `slots[k]`, then the state values
    /// `x[xs[k]]`; the other registers are the operations' results.
    consts: Vec<f64>,
    slots: Vec<u32>,
    xs: Vec<u32>,
    ops: Vec<Op>,
    unary: Vec<[u16; 2]>,
    binary: Vec<[u16; 3]>,
    /// The register of each result, in order.
    outs: Vec<u16>,
}

/// A value of the joined DAG.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Inst {
    Const(f64),
    T,
    Slot(u32),
    X(u32),
    Un(F1, u32),
    Bin(F2, u32, u32),
}

impl Inst {
    fn operands(self) -> (Option<u32>, Option<u32>) {
        match self {
            Inst::Un(_, a) => (Some(a), None),
            Inst::Bin(_, a, b) => (Some(a), Some(b)),
            _ => (None, None),
        }
    }

    fn is_leaf(self) -> bool {
        matches!(self, Inst::Const(_) | Inst::T | Inst::Slot(_) | Inst::X(_))
    }

    /// The kernel group of an elementary function call (`None` for other instances).
    fn kernel(self) -> Option<Kernel> {
        match self {
            Inst::Un(f, _) => f.kernel().map(Kernel::One),
            Inst::Bin(f, ..) => f.kernel().map(Kernel::Two),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Kernel {
    One(Unary),
    Two(Binary),
}

/// What the leaves of the joined DAG are.
#[derive(Clone, Copy)]
pub(crate) enum Leaves<'a> {
    /// Expressions at states `x[off..]`: a time-only node is the prepared slot `slot_of`
    /// gives it (every maximal time-only subtree of a compiled expression has one), `t`
    /// is the time.
    States(&'a dyn Fn(u32) -> Option<u32>),
    /// Time-only expressions at times `x[off]` (the slots themselves, at several times):
    /// every node is computed, `t` is `x[off]`.
    Times,
}

/// The joined DAG of the expressions, built instance by instance (operands first).
struct Join<'d> {
    dag: &'d ExprDag,
    leaves: Leaves<'d>,
    insts: Vec<Inst>,
    /// Instance of (node, state offset); `u32::MAX` for time-only nodes.
    index: HashMap<(u32, u32), u32>,
}

impl Join<'_> {
    /// The instance of `root` at the state `x[off..]`, with everything below it.
    fn add(&mut self, root: u32, off: u32) -> Option<u32> {
        let leaves = self.leaves;
        let key = |dag: &ExprDag, id: u32| {
            let shared = matches!(leaves, Leaves::States(_)) && dag.node(id).time_only;
            (id, if shared { u32::MAX } else { off })
        };
        let mut work = std::vec![(root, false)];
        while let Some((id, expanded)) = work.pop() {
            let k = key(self.dag, id);
            if self.index.contains_key(&k) {
                continue;
            }
            let node = self.dag.node(id);
            let leaf = match (node.kind, leaves) {
                (Kind::Const(bits), _) => Some(Inst::Const(f64::from_bits(bits))),
                (Kind::T, Leaves::States(_)) => Some(Inst::T),
                (Kind::T, Leaves::Times) => Some(Inst::X(off)),
                (Kind::X(j), Leaves::States(_)) => Some(Inst::X(off.checked_add(j)?)),
                (Kind::X(_), Leaves::Times) => return None,
                (_, Leaves::States(slot_of)) if node.time_only => Some(Inst::Slot(slot_of(id)?)),
                _ => None,
            };
            let inst = match (leaf, node.kind) {
                (Some(leaf), _) => leaf,
                (None, Kind::Un(f, a)) if expanded => Inst::Un(f, self.get(key(self.dag, a))?),
                (None, Kind::Bin(f, a, b)) if expanded => {
                    let (a, b) = (key(self.dag, a), key(self.dag, b));
                    Inst::Bin(f, self.get(a)?, self.get(b)?)
                }
                (None, Kind::Un(_, a)) => {
                    work.extend([(id, true), (a, false)]);
                    continue;
                }
                (None, Kind::Bin(_, a, b)) => {
                    work.extend([(id, true), (b, false), (a, false)]);
                    continue;
                }
                (None, _) => return None,
            };
            // (Beyond the registers there is no program: stop joining at once, whatever
            // the expressions' sizes.)
            if self.insts.len() + 1 >= REGS {
                return None;
            }
            self.index.insert(k, self.insts.len() as u32);
            self.insts.push(inst);
        }
        self.get(key(self.dag, root))
    }

    fn get(&self, key: (u32, u32)) -> Option<u32> {
        self.index.get(&key).copied()
    }
}

/// The wave of every elementary call (0 for the other instances), as the module says.
fn waves(insts: &[Inst]) -> Option<Vec<u32>> {
    let n = insts.len();
    let elem = |i: usize| u32::from(insts[i].kernel().is_some());
    let operands = |i: usize| {
        let (a, b) = insts[i].operands();
        a.into_iter().chain(b).map(|o| o as usize)
    };
    // The longest chain of calls ending at each instance, and starting above it.
    let mut asap = std::vec![0u32; n];
    for i in 0..n {
        asap[i] = operands(i).map(|o| asap[o]).max().unwrap_or(0) + elem(i);
    }
    let depth = asap.iter().copied().max().unwrap_or(0);
    let mut above = std::vec![0u32; n];
    for i in (0..n).rev() {
        let mine = above[i] + elem(i);
        for o in operands(i) {
            above[o] = above[o].max(mine);
        }
    }
    let mut wave = std::vec![0u32; n];
    for w in 1..=depth {
        // An instance is done when every call in it has a wave before this one.
        let mut done = std::vec![true; n];
        let mut ready: Vec<(Kernel, usize)> = Vec::new();
        for i in 0..n {
            let inputs = operands(i).all(|o| done[o]);
            match insts[i].kernel() {
                Some(k) => {
                    done[i] = wave[i] != 0 && wave[i] < w;
                    if wave[i] == 0 && inputs {
                        ready.push((k, i));
                    }
                }
                None => done[i] = inputs,
            }
        }
        let latest = |i: usize| depth - above[i];
        let forced: Vec<Kernel> = ready
            .iter()
            .filter(|&&(_, i)| latest(i) <= w)
            .map(|&(k, _)| k)
            .collect();
        for &(k, i) in &ready {
            if forced.contains(&k) {
                wave[i] = w;
            }
        }
    }
    let all = (0..n).all(|i| insts[i].kernel().is_none() || wave[i] != 0);
    all.then_some(wave)
}

impl Packed {
    /// The program of `outputs`: result `i` is the expression rooted at DAG node
    /// `outputs[i].0` at the state (or time) `x[outputs[i].1..]`, with the leaves
    /// `leaves`. `None` when some node has no slot, an expression of [`Leaves::Times`]
    /// reads the state, or the program would need more than [`REGS`] registers.
    pub(crate) fn compile(
        dag: &ExprDag,
        leaves: Leaves<'_>,
        outputs: &[(u32, u32)],
        single: Single,
    ) -> Option<Packed> {
        let mut join = Join {
            dag,
            leaves,
            insts: Vec::new(),
            index: HashMap::new(),
        };
        let roots: Vec<u32> = outputs
            .iter()
            .map(|&(root, off)| join.add(root, off))
            .collect::<Option<_>>()?;
        let insts = join.insts;
        let wave = waves(&insts)?;
        // Registers: the leaves by kind, then the results in the order they are made.
        let mut reg = std::vec![0u16; insts.len()];
        let mut packed = Packed {
            single,
            consts: Vec::new(),
            slots: Vec::new(),
            xs: Vec::new(),
            ops: Vec::new(),
            unary: Vec::new(),
            binary: Vec::new(),
            outs: Vec::new(),
        };
        let mut next = 0u16;
        macro_rules! place {
            ($i:expr) => {{
                reg[$i] = next;
                next += 1;
            }};
        }
        for (i, inst) in insts.iter().enumerate() {
            if let Inst::Const(c) = *inst {
                place!(i);
                packed.consts.push(c);
            }
        }
        // `t` has its register whether or not a leaf loads it.
        let t_reg = next;
        next += 1;
        for (i, inst) in insts.iter().enumerate() {
            match *inst {
                Inst::T => reg[i] = t_reg,
                Inst::Slot(k) => {
                    place!(i);
                    packed.slots.push(k);
                }
                _ => {}
            }
        }
        for (i, inst) in insts.iter().enumerate() {
            if let Inst::X(j) = *inst {
                place!(i);
                packed.xs.push(j);
            }
        }
        // The results of each wave's calls, then the operations that wait for them.
        let ready: Vec<u32> = {
            let mut r = std::vec![0u32; insts.len()];
            for (i, inst) in insts.iter().enumerate() {
                let (a, b) = inst.operands();
                let below = a.into_iter().chain(b).map(|o| r[o as usize]).max();
                r[i] = if inst.kernel().is_some() {
                    wave[i]
                } else {
                    below.unwrap_or(0)
                };
            }
            r
        };
        let depth = wave.iter().copied().max().unwrap_or(0);
        for w in 0..=depth {
            let mut groups: Vec<(Kernel, Vec<usize>)> = Vec::new();
            for (i, inst) in insts.iter().enumerate() {
                if let (Some(k), true) = (inst.kernel(), wave[i] == w) {
                    match groups.iter_mut().find(|g| g.0 == k) {
                        Some(g) => g.1.push(i),
                        None => groups.push((k, std::vec![i])),
                    }
                }
            }
            for (k, members) in groups {
                for part in members.chunks(PACK) {
                    for &i in part {
                        place!(i);
                    }
                    packed.call(k, part, &insts, &reg);
                }
            }
            for (i, inst) in insts.iter().enumerate() {
                if inst.is_leaf() || inst.kernel().is_some() || ready[i] != w {
                    continue;
                }
                place!(i);
                packed.ops.push(scalar(*inst, &reg, reg[i])?);
            }
        }
        packed.outs = roots.iter().map(|&i| reg[i as usize]).collect();
        Some(packed)
    }

    /// Appends one kernel call of `k` on the instances `part`.
    fn call(&mut self, k: Kernel, part: &[usize], insts: &[Inst], reg: &[u16]) {
        let n = part.len() as u8;
        let r = |i: u32| reg[i as usize];
        match (k, part) {
            (Kernel::One(f), &[i]) => {
                if let Inst::Un(_, a) = insts[i] {
                    self.ops.push(Op::Elem1(f, reg[i], r(a)));
                }
                return;
            }
            (Kernel::Two(f), &[i]) => {
                if let Inst::Bin(_, a, b) = insts[i] {
                    self.ops.push(Op::Elem21(f, reg[i], r(a), r(b)));
                }
                return;
            }
            _ => {}
        }
        match k {
            Kernel::One(f) => {
                self.ops.push(Op::Elem(f, self.unary.len() as u16, n));
                for &i in part {
                    if let Inst::Un(_, a) = insts[i] {
                        self.unary.push([reg[a as usize], reg[i]]);
                    }
                }
            }
            Kernel::Two(f) => {
                self.ops.push(Op::Elem2(f, self.binary.len() as u16, n));
                for &i in part {
                    if let Inst::Bin(_, a, b) = insts[i] {
                        self.binary.push([reg[a as usize], reg[b as usize], reg[i]]);
                    }
                }
            }
        }
    }

    /// The kernel calls of the program and their lanes, by function name (for the tests).
    #[cfg(test)]
    fn calls(&self) -> Vec<(Kernel, usize)> {
        let mut calls: Vec<(Kernel, usize)> = self
            .ops
            .iter()
            .filter_map(|op| match *op {
                Op::Elem1(f, ..) => Some((Kernel::One(f), 1)),
                Op::Elem21(f, ..) => Some((Kernel::Two(f), 1)),
                Op::Elem(f, _, n) => Some((Kernel::One(f), n as usize)),
                Op::Elem2(f, _, n) => Some((Kernel::Two(f), n as usize)),
                _ => None,
            })
            .collect();
        calls.sort_by_key(|&(k, n)| (std::format!("{k:?}"), n));
        calls
    }

    /// Evaluates every expression at time `t` (its state in `x`, the slots prepared at `t`
    /// in `slots`) into `out[i]`, for the first `out.len()` results. Never allocates,
    /// never panics; a missing state value or slot reads NaN, as in the stack evaluator.
    #[inline]
    pub fn run(&self, t: f64, x: &[f64], slots: &[f64], out: &mut [f64]) {
        self.run_with(t, x, slots, |i, v| {
            if let Some(o) = out.get_mut(i) {
                *o = v;
            }
        });
    }

    /// [`Packed::run`] handing result `i` to `write(i, value)`.
    #[inline]
    pub(crate) fn run_with(&self, t: f64, x: &[f64], slots: &[f64], write: impl FnMut(usize, f64)) {
        // The registers of this thread, kept from run to run: a program writes every
        // register before it reads it, so their old values do not matter (zeroing fresh
        // ones cost as much as a fifth of the paper's program).
        REGISTERS.with(|cell| match cell.try_borrow_mut() {
            Ok(mut r) => self.run_on(&mut r, t, x, slots, write),
            Err(_) => self.run_on(&mut [0.0; REGS], t, x, slots, write),
        });
    }

    #[inline(always)]
    fn run_on(
        &self,
        r: &mut [f64; REGS],
        t: f64,
        x: &[f64],
        slots: &[f64],
        mut write: impl FnMut(usize, f64),
    ) {
        const { assert!(REGS.is_power_of_two()) };
        let mask = REGS - 1;
        let get = |values: &[f64], i: u32| values.get(i as usize).copied().unwrap_or(f64::NAN);
        // (Each list first in its `zip`, so that its end takes no register.)
        let mut leaves = r.iter_mut();
        for (&c, o) in self.consts.iter().zip(&mut leaves) {
            *o = c;
        }
        if let Some(o) = leaves.next() {
            *o = t;
        }
        for (&k, o) in self.slots.iter().zip(&mut leaves) {
            *o = get(slots, k);
        }
        for (&j, o) in self.xs.iter().zip(&mut leaves) {
            *o = get(x, j);
        }
        macro_rules! r {
            ($i:expr) => {
                r[$i as usize & mask]
            };
        }
        for op in &self.ops {
            match *op {
                Op::Add(d, a, b) => r!(d) = r!(a) + r!(b),
                Op::Sub(d, a, b) => r!(d) = r!(a) - r!(b),
                Op::Mul(d, a, b) => r!(d) = r!(a) * r!(b),
                Op::Div(d, a, b) => r!(d) = r!(a) / r!(b),
                Op::Un(f, d, a) => r!(d) = f.exact(r!(a)),
                Op::Bin(f, d, a, b) => r!(d) = f.exact(r!(a), r!(b)),
                Op::Elem1(f, d, a) => r!(d) = self.single.unary(f, r!(a)),
                Op::Elem21(f, d, a, b) => r!(d) = self.single.binary(f, r!(a), r!(b)),
                Op::Elem(f, start, n) => {
                    let start = start as usize;
                    let args = self.unary.get(start..start + n as usize).unwrap_or(&[]);
                    let mut lanes = [0.0; PACK];
                    for (l, &[a, _]) in lanes.iter_mut().zip(args) {
                        *l = r!(a);
                    }
                    self.single.unary_lanes(f, &mut lanes, args.len());
                    for (&l, &[_, d]) in lanes.iter().zip(args) {
                        r!(d) = l;
                    }
                }
                Op::Elem2(f, start, n) => {
                    let start = start as usize;
                    let args = self.binary.get(start..start + n as usize).unwrap_or(&[]);
                    let (mut a, mut b) = ([0.0; PACK], [0.0; PACK]);
                    for ((la, lb), &[ra, rb, _]) in a.iter_mut().zip(&mut b).zip(args) {
                        (*la, *lb) = (r!(ra), r!(rb));
                    }
                    self.single.binary_lanes(f, &mut a, &b, args.len());
                    for (&l, &[.., d]) in a.iter().zip(args) {
                        r!(d) = l;
                    }
                }
            }
        }
        for (i, &k) in self.outs.iter().enumerate() {
            write(i, r!(k));
        }
    }
}

std::thread_local! {
    /// The registers of [`Packed::run`] on this thread.
    static REGISTERS: core::cell::RefCell<[f64; REGS]> =
        const { core::cell::RefCell::new([0.0; REGS]) };
}

/// The instruction of a scalar (not elementary) operation, its result in `d`.
fn scalar(inst: Inst, reg: &[u16], d: u16) -> Option<Op> {
    let r = |i: u32| reg[i as usize];
    Some(match inst {
        Inst::Un(f, a) => Op::Un(f, d, r(a)),
        Inst::Bin(F2::Add, a, b) => Op::Add(d, r(a), r(b)),
        Inst::Bin(F2::Sub, a, b) => Op::Sub(d, r(a), r(b)),
        Inst::Bin(F2::Mul, a, b) => Op::Mul(d, r(a), r(b)),
        Inst::Bin(F2::Div, a, b) => Op::Div(d, r(a), r(b)),
        Inst::Bin(f, a, b) => Op::Bin(f, d, r(a), r(b)),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::super::{ExprId, ExprSet};
    use super::*;
    use std::string::String;

    /// `sources[i]` compiled into one set (with `definitions`), packed at the states
    /// `x[i m..]`, and every result compared with the stack evaluator's, bit for bit.
    fn check(
        m: usize,
        definitions: &[(&str, &str)],
        sources: &[&str],
        x: &[f64],
        t: f64,
    ) -> Packed {
        let defs: Vec<(String, String)> = definitions
            .iter()
            .map(|&(n, s)| (n.into(), s.into()))
            .collect();
        let mut set = ExprSet::new(m, &defs).unwrap();
        let ids: Vec<ExprId> = sources.iter().map(|s| set.add("e", s).unwrap()).collect();
        set.share_time_slots().unwrap();
        let outputs: Vec<(ExprId, u32)> = ids
            .iter()
            .enumerate()
            .map(|(i, &id)| (id, (i * m) as u32))
            .collect();
        let packed = set.pack(&outputs).expect("packs");
        let mut slots = std::vec![0.0; set.time_slots()];
        set.prepare(t, &mut slots);
        let mut out = std::vec![7.0; sources.len()];
        packed.run(t, x, &slots, &mut out);
        for (i, &id) in ids.iter().enumerate() {
            let state = &x[(i * m).min(x.len())..((i + 1) * m).min(x.len())];
            let alone = set.eval(id, t, state, &slots);
            // (A NaN's payload is not a value: IEEE and Rust leave it open, and the
            // stack evaluator adds in either order.)
            let same = out[i].to_bits() == alone.to_bits() || (out[i].is_nan() && alone.is_nan());
            assert!(same, "{} at {state:?}: {} != {alone}", sources[i], out[i]);
        }
        packed
    }

    #[test]
    fn the_papers_five_drifts_are_four_kernel_calls_with_the_bits_of_each_alone() {
        let sources = [
            "u0*cos(t) + 0.2*sin(x)",
            "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
            "0.1*sin(x) + cos(2*pi*t)",
            "-x*cos(t) - sin(x) - cos(x)",
            "sin(x) + cos(exp(-x*t))",
        ];
        let u0 = [("u0", "2*cos(0.1*pi*t)/(1 + exp(-t))")];
        let mut packed = None;
        for (k, t) in [0.0, 0.37, 7.9, 1e4].into_iter().enumerate() {
            let x: Vec<f64> = (0..5)
                .map(|i| ((i + 3 * k) as f64 * 0.77).sin() * 3.0)
                .collect();
            packed = Some(check(1, &u0, &sources, &x, t));
        }
        // The five sin(x) in one call, then exp(-x t), then cos(x) with cos(exp(-x t))
        // and cbrt(sin(x)): 4 calls for the 9 of the agents one by one.
        assert_eq!(
            packed.unwrap().calls(),
            [
                (Kernel::One(Unary::Cbrt), 1),
                (Kernel::One(Unary::Cos), 2),
                (Kernel::One(Unary::Exp), 1),
                (Kernel::One(Unary::Sin), 5),
            ]
        );
    }

    #[test]
    fn every_operation_at_many_states_has_the_bits_of_each_alone() {
        // Twelve states of two components each (so a group of twelve calls is split
        // into kernel calls of PACK), every function and operator, repeated subtrees.
        let sources = [
            "sin(x[0]) * cos(x[1]) - tan(x[0] / 7)",
            "atan2(x[1], x[0]) + pow(abs(x[0]), 0.3) - x[0]^x[1]",
            "asin(sin(x[0])) + acos(cos(x[1])) + atan(x[0] - x[1])",
            "sinh(x[0] / 4) - cosh(x[1] / 5) * tanh(x[0])",
            "log(abs(x[1]) + 1e-3) + exp(-x[0] * t) + cbrt(x[1])",
            "sqrt(abs(x[0])) + sign(x[1]) + floor(x[0]) * ceil(x[1])",
            "min(x[0], t) - max(x[1], cos(t)) + sin(x[0])^2",
            "sin(sin(sin(x[0]))) + sin(x[1]) / (1 + sin(x[0]))",
            "q * x[1] + q",
            "3 * t + cos(t)",
            "x[1]",
            "2.5",
        ];
        let q = [("q", "sin(x[0]) + exp(-t)")];
        let mut x: Vec<f64> = (0..24).map(|k| ((k as f64) * 1.37).sin() * 9.0).collect();
        x[5] = f64::NAN;
        x[8] = f64::INFINITY;
        x[17] = 1e15;
        x[20] = -0.0;
        for t in [0.0, 0.61, 33.3] {
            check(2, &q, &sources, &x, t);
        }
        // A short state reads NaN, as in the stack evaluator.
        check(2, &q, &sources, &x[..13], 0.5);
    }

    #[test]
    fn a_call_waits_for_another_of_its_function_only_while_it_can() {
        // cos(x) could go at once; cos(exp(x)) has to wait for exp: one cos call of two.
        // sin(sin(x)) has to wait: the inner sin goes first, with sin(2 x).
        let packed = check(
            1,
            &[],
            &["cos(x) + cos(exp(x))", "sin(sin(x)) + sin(2*x)"],
            &[0.3, 1.1],
            0.0,
        );
        assert_eq!(
            packed.calls(),
            [
                (Kernel::One(Unary::Cos), 2),
                (Kernel::One(Unary::Exp), 1),
                (Kernel::One(Unary::Sin), 1),
                (Kernel::One(Unary::Sin), 2),
            ]
        );
    }

    #[test]
    fn too_many_values_for_the_registers_are_not_packed() {
        let mut set = ExprSet::new(1, &[]).unwrap();
        let long = (1..400)
            .map(|k| std::format!("sin(x + {k})"))
            .collect::<Vec<_>>()
            .join(" + ");
        let id = set.add("e", &long).unwrap();
        assert!(set.pack(&[(id, 0)]).is_none());
        assert!(set.pack(&[(ExprId(7), 0)]).is_none());
        let short = set.add("e", "sin(x) + cos(x)").unwrap();
        assert!(set.pack(&[(short, 0), (short, 1)]).is_some());
        // Four values at each state: 60 states fit in the 256 registers, 70 do not.
        let at = |n: u32| (0..n).map(|l| (short, l)).collect::<Vec<_>>();
        assert!(set.pack(&at(60)).is_some());
        assert!(set.pack(&at(70)).is_none());
    }
}
