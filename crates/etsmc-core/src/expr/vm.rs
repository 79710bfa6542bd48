//! The evaluator: a flat instruction list run over a fixed-size stack.
//!
//! The top of the stack lives in a local accumulator; the rest in a fixed array. An
//! operand that is a leaf (constant, `t`, `x[j]`, a slot) is folded into the instruction
//! that uses it, so `0.2*sin(x)` is three instructions: load `x[0]`, apply `sin`,
//! multiply by the constant `0.2`. Stack indices are masked to the array size, so no instruction
//! sequence can index out of bounds; the compiler checks that the real depth fits.

use super::func::{F1, F2};
use super::math::{Single, Unary};

/// Size of the evaluation stack (a power of two, for the index mask).
pub(crate) const STACK: usize = 32;

/// A value an instruction loads directly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Operand {
    Const(f64),
    T,
    /// State component `x[j]` (NaN if `x` is too short).
    X(u32),
    /// A prepared time-only value (NaN if the slot table is too short).
    Slot(u32),
}

/// One instruction. `acc` is the top of the stack, `pop` the value below it (removed).
///
/// The common operations on a leaf operand have their own variants (one dispatch instead
/// of three); [`Instr::push`], [`Instr::leaf_r`] and the other constructors pick them.
/// Suffixes name the leaf: `C` a constant, `T` the time, `X` a state component, `S` a
/// slot; `SubC(c)` is `acc - c`, `CSub(c)` is `c - acc`, and so on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Instr {
    PushC(f64),
    PushT,
    PushX(u32),
    PushS(u32),
    /// `acc = -acc`.
    Neg,
    /// `acc = f(acc)` ([`Instr::un`] gives the elementary functions [`Instr::Elem`]).
    Un(F1),
    /// `acc = f(acc)`, an elementary function (one kernel of [`math`](super::math), the
    /// function chosen when the program was compiled).
    Elem(Unary),
    /// `acc = pop + acc`.
    Add,
    /// `acc = pop - acc`.
    Sub,
    /// `acc = pop * acc`.
    Mul,
    /// `acc = pop / acc`.
    Div,
    /// `acc = f(pop, acc)`: the left operand was evaluated first.
    Bin(F2),
    /// `acc = acc - pop`.
    RSub,
    /// `acc = acc / pop`.
    RDiv,
    /// `acc = f(acc, pop)`: the right operand was evaluated first.
    RBin(F2),
    AddC(f64),
    SubC(f64),
    CSub(f64),
    MulC(f64),
    DivC(f64),
    CDiv(f64),
    AddT,
    SubT,
    TSub,
    MulT,
    DivT,
    TDiv,
    AddX(u32),
    SubX(u32),
    XSub(u32),
    MulX(u32),
    DivX(u32),
    XDiv(u32),
    AddS(u32),
    SubS(u32),
    SSub(u32),
    MulS(u32),
    DivS(u32),
    SDiv(u32),
    /// `acc = f(operand, acc)`: the left operand is a leaf.
    LeafL(F2, Operand),
    /// `acc = f(acc, operand)`: the right operand is a leaf.
    LeafR(F2, Operand),
}

impl Instr {
    /// Pushes `op`.
    pub(crate) fn push(op: Operand) -> Instr {
        match op {
            Operand::Const(c) => Instr::PushC(c),
            Operand::T => Instr::PushT,
            Operand::X(j) => Instr::PushX(j),
            Operand::Slot(k) => Instr::PushS(k),
        }
    }

    /// `acc = f(acc)`.
    pub(crate) fn un(f: F1) -> Instr {
        match (f, f.kernel()) {
            (F1::Neg, _) => Instr::Neg,
            (_, Some(k)) => Instr::Elem(k),
            (_, None) => Instr::Un(f),
        }
    }

    /// `acc = f(pop, acc)`.
    pub(crate) fn bin(f: F2) -> Instr {
        match f {
            F2::Add => Instr::Add,
            F2::Sub => Instr::Sub,
            F2::Mul => Instr::Mul,
            F2::Div => Instr::Div,
            _ => Instr::Bin(f),
        }
    }

    /// `acc = f(acc, pop)`.
    pub(crate) fn bin_rev(f: F2) -> Instr {
        match f {
            // IEEE addition and multiplication are commutative.
            F2::Add => Instr::Add,
            F2::Mul => Instr::Mul,
            F2::Sub => Instr::RSub,
            F2::Div => Instr::RDiv,
            _ => Instr::RBin(f),
        }
    }

    /// `acc = f(acc, op)`.
    pub(crate) fn leaf_r(f: F2, op: Operand) -> Instr {
        use Operand::{Const, Slot, T, X};
        match (f, op) {
            (F2::Add, Const(c)) => Instr::AddC(c),
            (F2::Sub, Const(c)) => Instr::SubC(c),
            (F2::Mul, Const(c)) => Instr::MulC(c),
            (F2::Div, Const(c)) => Instr::DivC(c),
            (F2::Add, T) => Instr::AddT,
            (F2::Sub, T) => Instr::SubT,
            (F2::Mul, T) => Instr::MulT,
            (F2::Div, T) => Instr::DivT,
            (F2::Add, X(j)) => Instr::AddX(j),
            (F2::Sub, X(j)) => Instr::SubX(j),
            (F2::Mul, X(j)) => Instr::MulX(j),
            (F2::Div, X(j)) => Instr::DivX(j),
            (F2::Add, Slot(k)) => Instr::AddS(k),
            (F2::Sub, Slot(k)) => Instr::SubS(k),
            (F2::Mul, Slot(k)) => Instr::MulS(k),
            (F2::Div, Slot(k)) => Instr::DivS(k),
            _ => Instr::LeafR(f, op),
        }
    }

    /// `acc = f(op, acc)`.
    pub(crate) fn leaf_l(f: F2, op: Operand) -> Instr {
        use Operand::{Const, Slot, T, X};
        match (f, op) {
            (F2::Add | F2::Mul, _) => Instr::leaf_r(f, op),
            (F2::Sub, Const(c)) => Instr::CSub(c),
            (F2::Div, Const(c)) => Instr::CDiv(c),
            (F2::Sub, T) => Instr::TSub,
            (F2::Div, T) => Instr::TDiv,
            (F2::Sub, X(j)) => Instr::XSub(j),
            (F2::Div, X(j)) => Instr::XDiv(j),
            (F2::Sub, Slot(k)) => Instr::SSub(k),
            (F2::Div, Slot(k)) => Instr::SDiv(k),
            _ => Instr::LeafL(f, op),
        }
    }

    /// How the instruction changes the stack depth.
    fn delta(self) -> isize {
        match self {
            Instr::PushC(_) | Instr::PushT | Instr::PushX(_) | Instr::PushS(_) => 1,
            Instr::Add
            | Instr::Sub
            | Instr::Mul
            | Instr::Div
            | Instr::Bin(_)
            | Instr::RSub
            | Instr::RDiv
            | Instr::RBin(_) => -1,
            _ => 0,
        }
    }
}

/// The deepest stack `code` reaches, or `None` if it is not a well-formed program (it
/// pops an empty stack or does not leave exactly one value).
pub(crate) fn max_depth(code: &[Instr]) -> Option<usize> {
    let mut depth: isize = 0;
    let mut max = 0;
    for ins in code {
        depth += ins.delta();
        if depth < 1 {
            return None;
        }
        max = max.max(depth);
    }
    (depth == 1).then_some(max as usize)
}

#[inline(always)]
fn load(op: Operand, t: f64, x: &[f64], slots: &[f64]) -> f64 {
    match op {
        Operand::Const(c) => c,
        Operand::T => t,
        Operand::X(j) => get(x, j),
        Operand::Slot(k) => get(slots, k),
    }
}

/// `values[i]`, or NaN if there is no such value.
#[inline(always)]
fn get(values: &[f64], i: u32) -> f64 {
    values.get(i as usize).copied().unwrap_or(f64::NAN)
}

/// Runs `code` at `(t, x)`. Never allocates, never panics; an empty program gives NaN.
#[inline]
pub(crate) fn run(code: &[Instr], t: f64, x: &[f64], slots: &[f64]) -> f64 {
    run_with(Single::new(), code, t, x, slots)
}

/// [`run`] with the elementary functions on `single`.
#[inline(always)]
fn run_with(single: Single, code: &[Instr], t: f64, x: &[f64], slots: &[f64]) -> f64 {
    // A well-formed program of `len` instructions is at most `(len + 1) / 2` deep, so
    // short ones (most) get a small stack that is cheaper to set up.
    if code.len() < 16 {
        run_on(&mut [0.0; 8], single, code, t, x, slots)
    } else {
        run_on(&mut [0.0; STACK], single, code, t, x, slots)
    }
}

/// What an evaluator keeps from one program to the next, so that a caller running many
/// short programs in a row (the drifts of agents of different kinds) sets it up once: the
/// SIMD level of the elementary functions. The values of a program live on a local array
/// of each run, sized by the program (zeroing it costs a short program less than
/// keeping a full one around).
#[derive(Clone, Copy, Debug)]
pub struct Stack {
    single: Single,
}

impl Stack {
    /// The evaluator of this CPU.
    pub fn new() -> Stack {
        Stack {
            single: Single::new(),
        }
    }

    /// The SIMD level of its elementary functions.
    pub(crate) fn single(&self) -> Single {
        self.single
    }

    /// [`run`] with this stack's set-up (the same value, bit for bit). Inlined into the
    /// caller's loop over programs: a call per short program costs as much as its body.
    #[inline(always)]
    pub(crate) fn run(&self, code: &[Instr], t: f64, x: &[f64], slots: &[f64]) -> f64 {
        run_with(self.single, code, t, x, slots)
    }
}

impl Default for Stack {
    fn default() -> Stack {
        Stack::new()
    }
}

/// [`run`] on a stack of `S` values (a power of two; indices are masked to it). A
/// well-formed program reads only values it pushed, so the stack's old contents do not
/// matter.
#[inline(always)]
fn run_on<const S: usize>(
    stack: &mut [f64; S],
    single: Single,
    code: &[Instr],
    t: f64,
    x: &[f64],
    slots: &[f64],
) -> f64 {
    const { assert!(S.is_power_of_two()) };
    let mask = S - 1;
    let mut sp = 0usize;
    let mut acc = f64::NAN;
    macro_rules! push {
        ($v:expr) => {{
            stack[sp & mask] = acc;
            sp = sp.wrapping_add(1);
            acc = $v;
        }};
    }
    macro_rules! pop {
        () => {{
            sp = sp.wrapping_sub(1);
            stack[sp & mask]
        }};
    }
    for ins in code {
        match *ins {
            Instr::PushC(c) => push!(c),
            Instr::PushT => push!(t),
            Instr::PushX(j) => push!(get(x, j)),
            Instr::PushS(k) => push!(get(slots, k)),
            Instr::Neg => acc = -acc,
            Instr::Un(f) => acc = f.apply_on(single, acc),
            Instr::Elem(k) => acc = single.unary(k, acc),
            Instr::Add => acc += pop!(),
            Instr::Sub => acc = pop!() - acc,
            Instr::Mul => acc *= pop!(),
            Instr::Div => acc = pop!() / acc,
            Instr::Bin(f) => acc = f.apply_on(single, pop!(), acc),
            Instr::RSub => acc -= pop!(),
            Instr::RDiv => acc /= pop!(),
            Instr::RBin(f) => acc = f.apply_on(single, acc, pop!()),
            Instr::AddC(c) => acc += c,
            Instr::SubC(c) => acc -= c,
            Instr::CSub(c) => acc = c - acc,
            Instr::MulC(c) => acc *= c,
            Instr::DivC(c) => acc /= c,
            Instr::CDiv(c) => acc = c / acc,
            Instr::AddT => acc += t,
            Instr::SubT => acc -= t,
            Instr::TSub => acc = t - acc,
            Instr::MulT => acc *= t,
            Instr::DivT => acc /= t,
            Instr::TDiv => acc = t / acc,
            Instr::AddX(j) => acc += get(x, j),
            Instr::SubX(j) => acc -= get(x, j),
            Instr::XSub(j) => acc = get(x, j) - acc,
            Instr::MulX(j) => acc *= get(x, j),
            Instr::DivX(j) => acc /= get(x, j),
            Instr::XDiv(j) => acc = get(x, j) / acc,
            Instr::AddS(k) => acc += get(slots, k),
            Instr::SubS(k) => acc -= get(slots, k),
            Instr::SSub(k) => acc = get(slots, k) - acc,
            Instr::MulS(k) => acc *= get(slots, k),
            Instr::DivS(k) => acc /= get(slots, k),
            Instr::SDiv(k) => acc = get(slots, k) / acc,
            Instr::LeafL(f, op) => acc = f.apply_on(single, load(op, t, x, slots), acc),
            Instr::LeafR(f, op) => acc = f.apply_on(single, acc, load(op, t, x, slots)),
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_both_operand_orders() {
        // (x - 1) / (t - x) with the right operand first, then reversed division.
        let code = [
            Instr::push(Operand::T),
            Instr::leaf_r(F2::Sub, Operand::X(0)),
            Instr::push(Operand::X(0)),
            Instr::leaf_r(F2::Sub, Operand::Const(1.0)),
            Instr::bin_rev(F2::Div),
        ];
        assert_eq!(max_depth(&code), Some(2));
        assert_eq!(run(&code, 5.0, &[3.0], &[]), (3.0 - 1.0) / (5.0 - 3.0));
        let code = [
            Instr::push(Operand::Slot(0)),
            Instr::push(Operand::Const(2.0)),
            Instr::bin(F2::Pow),
            Instr::leaf_l(F2::Sub, Operand::Const(1.0)),
        ];
        assert_eq!(run(&code, 0.0, &[], &[3.0]), 1.0 - 9.0);
        let code = [
            Instr::push(Operand::X(1)),
            Instr::leaf_l(F2::Atan2, Operand::T),
            Instr::leaf_r(F2::Max, Operand::Slot(0)),
        ];
        assert_eq!(run(&code, 2.0, &[0.0, 3.0], &[-1.0]), 2f64.atan2(3.0));
    }

    #[test]
    fn malformed_programs_do_not_panic() {
        assert!(run(&[], 0.0, &[], &[]).is_nan());
        let pops = [Instr::Add; 100];
        let _ = run(&pops, 0.0, &[], &[]);
        let pushes = [Instr::PushX(7); 100];
        assert!(run(&pushes, 0.0, &[1.0], &[]).is_nan());
        assert!(run(&[Instr::PushS(3)], 0.0, &[], &[1.0]).is_nan());
        assert!(run(&[Instr::PushT, Instr::SubX(1)], 0.0, &[1.0], &[]).is_nan());
        assert_eq!(max_depth(&pops), None);
        assert_eq!(max_depth(&pushes), None);
        assert_eq!(max_depth(&[Instr::PushT]), Some(1));
    }
}
