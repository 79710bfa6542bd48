//! The built-in operations: their names, arities and `f64` semantics.
//!
//! Constant folding and evaluation both go through [`F1::apply`] and [`F2::apply`] (the
//! lane evaluator through the same kernels of [`math`](super::math), named by
//! [`F1::kernel`] and [`F2::kernel`]), so a folded constant is bit-identical to what
//! evaluation would have produced.

use super::math::{Binary, Single, Unary};

/// An operation of one argument (unary minus and the one-argument functions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum F1 {
    Neg,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Log,
    Sqrt,
    Cbrt,
    Abs,
    Sign,
    Floor,
    Ceil,
}

/// An operation of two arguments (the binary operators and the two-argument functions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum F2 {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
    Min,
    Max,
}

/// A function callable by name in the source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Builtin {
    /// Takes one argument.
    One(F1),
    /// Takes two arguments.
    Two(F2),
}

impl Builtin {
    /// Number of arguments the function takes.
    pub(crate) fn arity(self) -> usize {
        match self {
            Builtin::One(_) => 1,
            Builtin::Two(_) => 2,
        }
    }
}

/// Every function name of the grammar, with its operation.
const FUNCTIONS: [(&str, Builtin); 21] = [
    ("sin", Builtin::One(F1::Sin)),
    ("cos", Builtin::One(F1::Cos)),
    ("tan", Builtin::One(F1::Tan)),
    ("asin", Builtin::One(F1::Asin)),
    ("acos", Builtin::One(F1::Acos)),
    ("atan", Builtin::One(F1::Atan)),
    ("atan2", Builtin::Two(F2::Atan2)),
    ("sinh", Builtin::One(F1::Sinh)),
    ("cosh", Builtin::One(F1::Cosh)),
    ("tanh", Builtin::One(F1::Tanh)),
    ("exp", Builtin::One(F1::Exp)),
    ("log", Builtin::One(F1::Log)),
    ("sqrt", Builtin::One(F1::Sqrt)),
    ("cbrt", Builtin::One(F1::Cbrt)),
    ("abs", Builtin::One(F1::Abs)),
    ("sign", Builtin::One(F1::Sign)),
    ("min", Builtin::Two(F2::Min)),
    ("max", Builtin::Two(F2::Max)),
    ("pow", Builtin::Two(F2::Pow)),
    ("floor", Builtin::One(F1::Floor)),
    ("ceil", Builtin::One(F1::Ceil)),
];

/// Every function name of the grammar with its number of arguments, in the order of the
/// table (docs/scenario.md; `etsmc.expressions.FUNCTIONS`).
pub fn functions() -> impl Iterator<Item = (&'static str, usize)> {
    FUNCTIONS
        .iter()
        .map(|&(name, builtin)| (name, builtin.arity()))
}

/// The function called `name`, if there is one.
pub(crate) fn lookup(name: &str) -> Option<Builtin> {
    FUNCTIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, builtin)| builtin)
}

/// Names that are not functions but still reserved: the variables and the constants.
pub(crate) const RESERVED: [&str; 4] = ["t", "x", "pi", "e"];

/// `true` if `name` is a built-in name (variable, constant or function).
pub(crate) fn is_reserved(name: &str) -> bool {
    RESERVED.contains(&name) || lookup(name).is_some()
}

/// The sign of `v`: `1`, `-1`, `0` for either zero, NaN for NaN.
#[inline]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else if v == 0.0 {
        0.0
    } else {
        f64::NAN
    }
}

impl F1 {
    /// The kernel of an elementary function (trigonometric, hyperbolic, `exp`, `log`,
    /// `cbrt`), which [`math`] computes with SIMD kernels; `None` for the others, which are
    /// one IEEE operation each.
    #[inline]
    pub(crate) fn kernel(self) -> Option<Unary> {
        Some(match self {
            F1::Sin => Unary::Sin,
            F1::Cos => Unary::Cos,
            F1::Tan => Unary::Tan,
            F1::Asin => Unary::Asin,
            F1::Acos => Unary::Acos,
            F1::Atan => Unary::Atan,
            F1::Sinh => Unary::Sinh,
            F1::Cosh => Unary::Cosh,
            F1::Tanh => Unary::Tanh,
            F1::Exp => Unary::Exp,
            F1::Log => Unary::Log,
            F1::Cbrt => Unary::Cbrt,
            F1::Neg | F1::Sqrt | F1::Abs | F1::Sign | F1::Floor | F1::Ceil => return None,
        })
    }

    /// Applies the operation.
    #[inline]
    pub(crate) fn apply(self, v: f64) -> f64 {
        self.apply_on(Single::new(), v)
    }

    /// Applies the operation, an elementary function on the SIMD level `single` (found
    /// once by the caller; the same bits as [`F1::apply`]).
    #[inline(always)]
    pub(crate) fn apply_on(self, single: Single, v: f64) -> f64 {
        match self.kernel() {
            Some(k) => single.unary(k, v),
            None => self.exact(v),
        }
    }

    /// Applies an operation that is not elementary (one IEEE operation; NaN otherwise).
    #[inline]
    pub(crate) fn exact(self, v: f64) -> f64 {
        match self {
            F1::Neg => -v,
            F1::Sqrt => v.sqrt(),
            F1::Abs => v.abs(),
            F1::Sign => sign(v),
            F1::Floor => v.floor(),
            F1::Ceil => v.ceil(),
            _ => f64::NAN,
        }
    }
}

impl F2 {
    /// The kernel of `pow` and `atan2`, which [`math`] computes with SIMD kernels; `None`
    /// for the others.
    #[inline]
    pub(crate) fn kernel(self) -> Option<Binary> {
        match self {
            F2::Pow => Some(Binary::Pow),
            F2::Atan2 => Some(Binary::Atan2),
            F2::Add | F2::Sub | F2::Mul | F2::Div | F2::Min | F2::Max => None,
        }
    }

    /// Applies the operation to `(a, b)`: `a + b`, `a ^ b`, `atan2(a, b)`, `min(a, b)`, ...
    #[inline]
    pub(crate) fn apply(self, a: f64, b: f64) -> f64 {
        self.apply_on(Single::new(), a, b)
    }

    /// [`F2::apply`] with `pow` and `atan2` on the SIMD level `single` (same bits).
    #[inline(always)]
    pub(crate) fn apply_on(self, single: Single, a: f64, b: f64) -> f64 {
        match self.kernel() {
            Some(k) => single.binary(k, a, b),
            None => self.exact(a, b),
        }
    }

    /// Applies an operation that is not elementary (NaN for `pow` and `atan2`).
    #[inline]
    pub(crate) fn exact(self, a: f64, b: f64) -> f64 {
        match self {
            F2::Add => a + b,
            F2::Sub => a - b,
            F2::Mul => a * b,
            F2::Div => a / b,
            F2::Min => a.min(b),
            F2::Max => a.max(b),
            F2::Pow | F2::Atan2 => f64::NAN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    #[test]
    fn every_function_is_found_with_its_arity() {
        for (name, builtin) in FUNCTIONS {
            assert_eq!(lookup(name), Some(builtin));
            assert!(is_reserved(name));
        }
        assert_eq!(lookup("atan2").map(Builtin::arity), Some(2));
        assert_eq!(lookup("sin").map(Builtin::arity), Some(1));
        assert_eq!(lookup("sine"), None);
        assert!(is_reserved("pi") && is_reserved("t") && !is_reserved("u0"));
    }

    #[test]
    fn every_kernel_is_the_kernel_of_one_function_of_the_grammar() {
        let kernels: Vec<Unary> = FUNCTIONS
            .iter()
            .filter_map(|&(_, builtin)| match builtin {
                Builtin::One(f) => f.kernel(),
                Builtin::Two(_) => None,
            })
            .collect();
        assert_eq!(kernels.len(), Unary::ALL.len());
        for k in Unary::ALL {
            assert_eq!(kernels.iter().filter(|&&x| x == k).count(), 1, "{k:?}");
        }
        assert_eq!(F1::Neg.kernel(), None);
        assert_eq!(lookup("pow"), Some(Builtin::Two(F2::Pow)));
        assert_eq!(F2::Pow.kernel(), Some(Binary::Pow));
        assert_eq!(F2::Max.kernel(), None);
    }

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(F1::Sign.apply(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(F1::Sign.apply(-0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(F1::Sign.apply(-3.0), -1.0);
        assert_eq!(F1::Sign.apply(f64::INFINITY), 1.0);
        assert!(F1::Sign.apply(f64::NAN).is_nan());
    }
}
