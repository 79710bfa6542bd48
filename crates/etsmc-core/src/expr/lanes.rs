//! The evaluator run over many states at once: one program, one time, `n` states.
//!
//! Each instruction is applied to a block of up to [`W`] lanes before the next one is
//! decoded, so the cost of decoding is shared by the lanes, and arithmetic on the lanes
//! is a plain loop the compiler can vectorize. Every lane performs exactly the
//! operations of [`vm::run`](super::vm::run) in the same order, so each lane's result is
//! bit-identical to a scalar evaluation at its state.

use super::func::{F1, F2};
use super::math;
use super::vm::{Instr, Operand, STACK};

/// Lanes per block.
pub(crate) const W: usize = 16;
/// The stack of a shallow program (most are): the rows zeroed per call are these only.
const SHALLOW: usize = 8;

type Lanes = [f64; W];

/// The state component `x[j]` of the lanes `base..base + w`: for m = 1 and a whole block,
/// the block of `xs` itself (read in place, no copy); otherwise gathered into `dst` (NaN
/// where missing), which is returned.
#[inline(always)]
fn x_lanes<'a>(
    dst: &'a mut Lanes,
    xs: &'a [f64],
    m: usize,
    base: usize,
    w: usize,
    j: u32,
) -> &'a Lanes {
    let j = j as usize;
    // The usual case: the whole block is there.
    if j < m
        && let Some(block) = xs.get(base * m..(base + w) * m)
    {
        if m == 1 {
            match <&Lanes>::try_from(block) {
                Ok(whole) => return whole,
                Err(_) => dst[..w].copy_from_slice(block),
            }
        } else {
            for (o, row) in dst.iter_mut().zip(block.chunks_exact(m)) {
                *o = row[j];
            }
        }
        return dst;
    }
    for (l, o) in dst.iter_mut().enumerate().take(w) {
        *o = if j < m {
            xs.get((base + l) * m + j).copied().unwrap_or(f64::NAN)
        } else {
            f64::NAN
        };
    }
    dst
}

/// `dst[l] = f(dst[l])` for every lane, the operation chosen once.
#[inline(always)]
fn unary(f: F1, dst: &mut Lanes, w: usize) {
    // Operations that are one machine instruction run over all W lanes (as `apply2!`'s
    // arithmetic), calls over the `w` live ones.
    macro_rules! each {
        ($n:expr, |$v:ident| $e:expr) => {
            for a in dst[..$n].iter_mut() {
                let $v = *a;
                *a = $e;
            }
        };
    }
    if let Some(kernel) = f.kernel() {
        // SIMD kernels over all W lanes (each lane independent of the others).
        return math::unary(kernel, dst);
    }
    match f {
        F1::Neg => each!(W, |v| -v),
        F1::Sqrt => each!(W, |v| v.sqrt()),
        F1::Abs => each!(W, |v| v.abs()),
        _ => each!(w, |v| f.apply(v)),
    }
}

/// `dst[l] = f(dst[l], b(l))` if `dst_first`, else `f(b(l), dst[l])`, for every lane;
/// the operation and the order are chosen once.
macro_rules! apply2 {
    ($f:expr, $dst:expr, $w:expr, $first:expr, |$l:ident| $b:expr) => {{
        let dst: &mut Lanes = $dst;
        // Arithmetic runs over all W lanes (a fixed-length loop the compiler unrolls and
        // vectorizes; lanes past `w` hold numbers that are never written out), calls
        // only over the `w` live ones.
        macro_rules! each {
            ($n:expr, |$x:ident, $y:ident| $e:expr) => {
                if $first {
                    for $l in 0..$n {
                        let ($x, $y) = (dst[$l], $b);
                        dst[$l] = $e;
                    }
                } else {
                    for $l in 0..$n {
                        let ($x, $y) = ($b, dst[$l]);
                        dst[$l] = $e;
                    }
                }
            };
        }
        match $f {
            F2::Add => each!(W, |a, b| a + b),
            F2::Sub => each!(W, |a, b| a - b),
            F2::Mul => each!(W, |a, b| a * b),
            F2::Div => each!(W, |a, b| a / b),
            f => match f.kernel() {
                // `pow` and `atan2`: SIMD kernels over all W lanes.
                Some(kernel) => {
                    let mut other: Lanes = [0.0; W];
                    for $l in 0..W {
                        other[$l] = $b;
                    }
                    if $first {
                        math::binary(kernel, dst, &other);
                    } else {
                        math::binary(kernel, &mut other, dst);
                        *dst = other;
                    }
                }
                None => each!($w, |a, b| f.apply(a, b)),
            },
        }
    }};
}

/// The rows `i` and `j` (`i != j`) of the stack, both mutable.
#[inline(always)]
fn rows<const D: usize>(stack: &mut [Lanes; D], i: usize, j: usize) -> (&mut Lanes, &mut Lanes) {
    if i < j {
        let (lo, hi) = stack.split_at_mut(j);
        (&mut lo[i], &mut hi[0])
    } else {
        let (lo, hi) = stack.split_at_mut(i);
        (&mut hi[0], &mut lo[j])
    }
}

/// [`run_at_depth`] of `code`, its depth found here (for the tests).
#[cfg(test)]
pub(crate) fn run(
    code: &[Instr],
    t: f64,
    xs: &[f64],
    m: usize,
    slots: &[f64],
    out: &mut [f64],
    c: usize,
) {
    run_at_depth(code, super::vm::max_depth(code), t, xs, m, slots, out, c);
}

/// Runs `code` at time `t` for the states `xs` (state `l` is `xs[l m..(l + 1) m]`),
/// writing the value for state `l` to `out[l m + c]`. Never allocates, never panics;
/// missing values read as NaN, as in the scalar evaluator.
///
/// The whole stack, its top included, is rows of lanes; an instruction works in place on
/// the top row (and the row below it for a binary operation), so no row is copied.
/// `depth` is the program's [`super::vm::max_depth`], found once when it was compiled: a
/// well-formed program never reaches below it, so a smaller stack gives the same
/// values; a malformed one (`None`) gets the full stack and its wrap-around.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn run_at_depth(
    code: &[Instr],
    depth: Option<usize>,
    t: f64,
    xs: &[f64],
    m: usize,
    slots: &[f64],
    out: &mut [f64],
    c: usize,
) {
    if depth.is_some_and(|d| d <= SHALLOW) {
        run_on::<SHALLOW>(code, t, xs, m, slots, out, c);
    } else {
        run_on::<STACK>(code, t, xs, m, slots, out, c);
    }
}

/// [`run`] on a stack of `D` rows (a power of two: the row index wraps around it).
fn run_on<const D: usize>(
    code: &[Instr],
    t: f64,
    xs: &[f64],
    m: usize,
    slots: &[f64],
    out: &mut [f64],
    c: usize,
) {
    let mask = D - 1;
    let m = m.max(1);
    let n = out.len() / m;
    let slot = |k: u32| slots.get(k as usize).copied().unwrap_or(f64::NAN);
    // Zeroed once per call; later blocks reuse it (a well-formed program never reads a
    // stale row, and a malformed one reads initialized numbers).
    let mut stack = [[0.0f64; W]; D];
    let mut xv: Lanes = [0.0; W];
    let mut base = 0;
    while base < n {
        let w = W.min(n - base);
        // The top row; the scalar evaluator's initial accumulator is NaN.
        let mut top = 0usize;
        stack[0] = [f64::NAN; W];
        for ins in code {
            macro_rules! acc {
                () => {
                    &mut stack[top & mask]
                };
            }
            // `acc = f(pop, acc)` (`below_first`) or `f(acc, pop)`, into the row below.
            macro_rules! pop2 {
                ($f:expr, $below_first:expr) => {{
                    let (below, acc) = rows(&mut stack, top.wrapping_sub(1) & mask, top & mask);
                    apply2!($f, below, w, $below_first, |l| acc[l]);
                    top = top.wrapping_sub(1);
                }};
            }
            macro_rules! push {
                () => {{
                    top = top.wrapping_add(1);
                    &mut stack[top & mask]
                }};
            }
            match *ins {
                Instr::PushC(v) => *push!() = [v; W],
                Instr::PushT => *push!() = [t; W],
                Instr::PushX(j) => {
                    let row = *x_lanes(&mut xv, xs, m, base, w, j);
                    *push!() = row;
                }
                Instr::PushS(k) => *push!() = [slot(k); W],
                Instr::Neg => unary(F1::Neg, acc!(), w),
                Instr::Un(f) => unary(f, acc!(), w),
                Instr::Elem(k) => math::unary(k, acc!()),
                // Scalar: Add is `acc + pop`, Mul `acc * pop`, Sub `pop - acc`, ...
                Instr::Add => pop2!(F2::Add, false),
                Instr::Mul => pop2!(F2::Mul, false),
                Instr::Sub => pop2!(F2::Sub, true),
                Instr::Div => pop2!(F2::Div, true),
                Instr::Bin(f) => pop2!(f, true),
                Instr::RSub => pop2!(F2::Sub, false),
                Instr::RDiv => pop2!(F2::Div, false),
                Instr::RBin(f) => pop2!(f, false),
                Instr::AddC(v) => apply2!(F2::Add, acc!(), w, true, |_l| v),
                Instr::SubC(v) => apply2!(F2::Sub, acc!(), w, true, |_l| v),
                Instr::CSub(v) => apply2!(F2::Sub, acc!(), w, false, |_l| v),
                Instr::MulC(v) => apply2!(F2::Mul, acc!(), w, true, |_l| v),
                Instr::DivC(v) => apply2!(F2::Div, acc!(), w, true, |_l| v),
                Instr::CDiv(v) => apply2!(F2::Div, acc!(), w, false, |_l| v),
                Instr::AddT => apply2!(F2::Add, acc!(), w, true, |_l| t),
                Instr::SubT => apply2!(F2::Sub, acc!(), w, true, |_l| t),
                Instr::TSub => apply2!(F2::Sub, acc!(), w, false, |_l| t),
                Instr::MulT => apply2!(F2::Mul, acc!(), w, true, |_l| t),
                Instr::DivT => apply2!(F2::Div, acc!(), w, true, |_l| t),
                Instr::TDiv => apply2!(F2::Div, acc!(), w, false, |_l| t),
                Instr::AddS(k) => apply2!(F2::Add, acc!(), w, true, |_l| slot(k)),
                Instr::SubS(k) => apply2!(F2::Sub, acc!(), w, true, |_l| slot(k)),
                Instr::SSub(k) => apply2!(F2::Sub, acc!(), w, false, |_l| slot(k)),
                Instr::MulS(k) => apply2!(F2::Mul, acc!(), w, true, |_l| slot(k)),
                Instr::DivS(k) => apply2!(F2::Div, acc!(), w, true, |_l| slot(k)),
                Instr::SDiv(k) => apply2!(F2::Div, acc!(), w, false, |_l| slot(k)),
                Instr::AddX(j)
                | Instr::SubX(j)
                | Instr::XSub(j)
                | Instr::MulX(j)
                | Instr::DivX(j)
                | Instr::XDiv(j) => {
                    let xb = x_lanes(&mut xv, xs, m, base, w, j);
                    let (f, first) = match *ins {
                        Instr::AddX(_) => (F2::Add, true),
                        Instr::SubX(_) => (F2::Sub, true),
                        Instr::XSub(_) => (F2::Sub, false),
                        Instr::MulX(_) => (F2::Mul, true),
                        Instr::DivX(_) => (F2::Div, true),
                        _ => (F2::Div, false),
                    };
                    apply2!(f, acc!(), w, first, |l| xb[l]);
                }
                Instr::LeafL(f, op) | Instr::LeafR(f, op) => {
                    let first = matches!(*ins, Instr::LeafR(..));
                    match op {
                        Operand::Const(v) => apply2!(f, acc!(), w, first, |_l| v),
                        Operand::T => apply2!(f, acc!(), w, first, |_l| t),
                        Operand::Slot(k) => apply2!(f, acc!(), w, first, |_l| slot(k)),
                        Operand::X(j) => {
                            let xb = x_lanes(&mut xv, xs, m, base, w, j);
                            apply2!(f, acc!(), w, first, |l| xb[l]);
                        }
                    }
                }
            }
        }
        let acc = &stack[top & mask];
        match out.get_mut(base * m..(base + w) * m) {
            Some(block) if m == 1 && c == 0 => {
                // A whole block as one fixed-length copy (no `memcpy` call).
                if let Ok(whole) = <&mut Lanes>::try_from(&mut *block) {
                    *whole = *acc;
                } else {
                    block.copy_from_slice(&acc[..w]);
                }
            }
            Some(block) if c < m => {
                for (row, &v) in block.chunks_exact_mut(m).zip(acc) {
                    row[c] = v;
                }
            }
            _ => {
                for (l, &v) in acc.iter().enumerate().take(w) {
                    if let Some(o) = out.get_mut((base + l) * m + c) {
                        *o = v;
                    }
                }
            }
        }
        base += w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::vm;

    #[test]
    fn every_lane_equals_the_scalar_evaluator() {
        let code = [
            Instr::push(Operand::X(1)),
            Instr::un(F1::Sin),
            Instr::leaf_r(F2::Mul, Operand::X(0)),
            Instr::push(Operand::T),
            Instr::leaf_r(F2::Pow, Operand::Const(1.5)),
            Instr::bin_rev(F2::Div),
            Instr::leaf_l(F2::Atan2, Operand::Slot(0)),
        ];
        let m = 2;
        for n in [0, 1, 3, W, W + 1, 3 * W + 5] {
            let xs: std::vec::Vec<f64> =
                (0..n * m).map(|k| (k as f64 * 0.37).sin() * 5.0).collect();
            let mut out = std::vec![7.0; n * m];
            run(&code, 0.8, &xs, m, &[0.3], &mut out, 1);
            for l in 0..n {
                let s = vm::run(&code, 0.8, &xs[l * m..(l + 1) * m], &[0.3]);
                assert_eq!(out[l * m + 1].to_bits(), s.to_bits(), "lane {l} of {n}");
                assert_eq!(out[l * m], 7.0, "other component untouched");
            }
        }
    }

    #[test]
    fn a_program_deeper_than_the_shallow_stack_equals_the_scalar_evaluator() {
        // x, then 11 pushes of sin(x + k) (depth 12), folded back with alternating ops.
        let mut code = std::vec![Instr::push(Operand::X(0))];
        for k in 0..11 {
            code.push(Instr::push(Operand::X(0)));
            code.push(Instr::leaf_r(F2::Add, Operand::Const(k as f64)));
            code.push(Instr::un(F1::Sin));
        }
        for k in 0..11 {
            code.push(Instr::bin_rev(if k % 2 == 0 { F2::Sub } else { F2::Div }));
        }
        assert_eq!(vm::max_depth(&code), Some(12));
        let xs: std::vec::Vec<f64> = (0..2 * W + 3).map(|k| k as f64 * 0.61 - 9.0).collect();
        let mut out = std::vec![0.0; xs.len()];
        run(&code, 0.0, &xs, 1, &[], &mut out, 0);
        for (l, &x) in xs.iter().enumerate() {
            let s = vm::run(&code, 0.0, &[x], &[]);
            assert_eq!(out[l].to_bits(), s.to_bits(), "lane {l}");
        }
    }

    #[test]
    fn malformed_programs_do_not_panic() {
        let mut out = [0.0; 40];
        run(&[Instr::Add; 100], 0.0, &[1.0; 40], 1, &[], &mut out, 0);
        run(
            &[Instr::PushX(7); 100],
            0.0,
            &[1.0; 40],
            1,
            &[],
            &mut out,
            0,
        );
        assert!(out.iter().all(|v| v.is_nan()));
        run(&[], 0.0, &[1.0; 40], 1, &[], &mut out, 0);
        assert!(out.iter().all(|v| v.is_nan()));
        run(&[Instr::PushX(0)], 0.0, &[1.0; 3], 1, &[], &mut out, 0);
        assert_eq!(out[..3], [1.0; 3]);
        assert!(out[3..].iter().all(|v| v.is_nan()));
    }
}
