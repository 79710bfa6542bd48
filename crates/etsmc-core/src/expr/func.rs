//! The built-in operations: their names, arities and `f64` semantics.
//!
//! Constant folding and evaluation both go through [`F1::apply`] and [`F2::apply`], so a
//! folded constant is bit-identical to what evaluation would have produced.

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
    /// Applies the operation.
    #[inline]
    pub(crate) fn apply(self, v: f64) -> f64 {
        match self {
            F1::Neg => -v,
            F1::Sin => v.sin(),
            F1::Cos => v.cos(),
            F1::Tan => v.tan(),
            F1::Asin => v.asin(),
            F1::Acos => v.acos(),
            F1::Atan => v.atan(),
            F1::Sinh => v.sinh(),
            F1::Cosh => v.cosh(),
            F1::Tanh => v.tanh(),
            F1::Exp => v.exp(),
            F1::Log => v.ln(),
            F1::Sqrt => v.sqrt(),
            F1::Cbrt => v.cbrt(),
            F1::Abs => v.abs(),
            F1::Sign => sign(v),
            F1::Floor => v.floor(),
            F1::Ceil => v.ceil(),
        }
    }
}

impl F2 {
    /// Applies the operation to `(a, b)`: `a + b`, `a ^ b`, `atan2(a, b)`, `min(a, b)`, ...
    #[inline]
    pub(crate) fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            F2::Add => a + b,
            F2::Sub => a - b,
            F2::Mul => a * b,
            F2::Div => a / b,
            F2::Pow => a.powf(b),
            F2::Atan2 => a.atan2(b),
            F2::Min => a.min(b),
            F2::Max => a.max(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn sign_of_zero_is_zero() {
        assert_eq!(F1::Sign.apply(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(F1::Sign.apply(-0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(F1::Sign.apply(-3.0), -1.0);
        assert_eq!(F1::Sign.apply(f64::INFINITY), 1.0);
        assert!(F1::Sign.apply(f64::NAN).is_nan());
    }
}
