//! The elementary functions of expressions: SLEEF's 1-ULP algorithms (the `u10` kernels of
//! the crate `elem-simd-math`), run on the widest SIMD level the CPU has, chosen at run time
//! (AVX-512, AVX2 + FMA, SSE4.2 or SSE2 on x86-64; NEON on aarch64).
//!
//! Each value is a function of its own argument only, bit for bit:
//! - every lane of a vector is computed independently of the others (the trigonometric
//!   functions use SLEEF's `deterministic` variants, which choose their range reduction lane
//!   by lane, and the other kernels have no branch across lanes);
//! - every SIMD level gives the same bits: the kernels use fused multiply-adds everywhere,
//!   emulated exactly (and slowly) on a CPU without FMA;
//! - a single value ([`sin`] and the others, used by the scalar evaluator and constant
//!   folding) runs the same kernel on a vector of copies of itself.
//!
//! So a follower's numbers do not depend on the lane it occupies, on how full its block is,
//! on the thread count, or on whether it ran alone, in a swarm or in a sweep (README,
//! Semantics). They differ from the C library's functions in the last bit for some
//! arguments (both are within 1 ULP of the exact value; `tests/test_ulp.py` measures it
//! against mpmath).

use elem_simd_math::common::F64s;
use elem_simd_math::f64x::u10;
use fearless_simd::{Level, Select, Simd, SimdBase, dispatch};

/// An elementary function of one argument: the kernels of this module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Unary {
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
    Cbrt,
}

impl Unary {
    /// Every function of one argument.
    #[cfg(test)]
    pub(crate) const ALL: [Unary; 12] = [
        Unary::Sin,
        Unary::Cos,
        Unary::Tan,
        Unary::Asin,
        Unary::Acos,
        Unary::Atan,
        Unary::Sinh,
        Unary::Cosh,
        Unary::Tanh,
        Unary::Exp,
        Unary::Log,
        Unary::Cbrt,
    ];
}

/// An elementary function of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Binary {
    Pow,
    Atan2,
}

/// Applies `$kernel` to every vector of `$lanes`, and to a leftover lane (none when the
/// block is a multiple of the vector length) as a vector of its copies; each function is
/// dispatched on its own, so that one stack frame holds one kernel (debug builds inline
/// every helper into the dispatched closure).
macro_rules! over {
    ($level:expr, $lanes:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, lanes: &mut [f64]) {
            // The vector length (not `F64s::<S>::LEN`: clippy 1.95's match_same_arms
            // crashes on that constant in a match arm).
            let n = F64s::<S>::splat(simd, 0.0).as_slice().len();
            let mut chunks = lanes.chunks_exact_mut(n);
            for c in &mut chunks {
                $kernel(simd, F64s::<S>::from_slice(simd, c)).store_slice(c);
            }
            for x in chunks.into_remainder() {
                *x = $kernel(simd, F64s::<S>::splat(simd, *x)).as_slice()[0];
            }
        }
        let lanes: &mut [f64] = $lanes;
        dispatch!($level, simd => on(simd, lanes))
    }};
}

/// The same for a kernel of two arguments: `a[l] = f(a[l], b[l])`.
macro_rules! over2 {
    ($level:expr, $a:expr, $b:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, a: &mut [f64], b: &[f64]) {
            // The vector length (not `F64s::<S>::LEN`: clippy 1.95's match_same_arms
            // crashes on that constant in a match arm).
            let n = F64s::<S>::splat(simd, 0.0).as_slice().len();
            let mut chunks = a.chunks_exact_mut(n);
            let mut others = b.chunks_exact(n);
            for (c, o) in (&mut chunks).zip(&mut others) {
                let (x, y) = (F64s::<S>::from_slice(simd, c), F64s::<S>::from_slice(simd, o));
                $kernel(simd, x, y).store_slice(c);
            }
            for (x, &y) in chunks.into_remainder().iter_mut().zip(others.remainder()) {
                let (vx, vy) = (F64s::<S>::splat(simd, *x), F64s::<S>::splat(simd, y));
                *x = $kernel(simd, vx, vy).as_slice()[0];
            }
        }
        let (a, b): (&mut [f64], &[f64]) = ($a, $b);
        dispatch!($level, simd => on(simd, a, b))
    }};
}

/// `$mac!($($args)*, kernel)` with the kernel of the function of one argument `$f`: the
/// one table of the functions and their kernels, for every way of applying them.
macro_rules! by_unary {
    ($f:expr, $mac:ident!($($args:tt)*)) => {
        match $f {
            Unary::Sin => $mac!($($args)*, u10::sin_deterministic),
            Unary::Cos => $mac!($($args)*, u10::cos_deterministic),
            Unary::Tan => $mac!($($args)*, u10::tan_deterministic),
            Unary::Asin => $mac!($($args)*, u10::asin),
            Unary::Acos => $mac!($($args)*, u10::acos),
            Unary::Atan => $mac!($($args)*, u10::atan),
            Unary::Sinh => $mac!($($args)*, u10::sinh),
            Unary::Cosh => $mac!($($args)*, u10::cosh),
            Unary::Tanh => $mac!($($args)*, u10::tanh),
            Unary::Exp => $mac!($($args)*, u10::exp),
            Unary::Log => $mac!($($args)*, u10::log),
            Unary::Cbrt => $mac!($($args)*, u10::cbrt),
        }
    };
}

/// The same for the functions of two arguments.
macro_rules! by_binary {
    ($f:expr, $mac:ident!($($args:tt)*)) => {
        match $f {
            Binary::Pow => $mac!($($args)*, pow_kernel),
            Binary::Atan2 => $mac!($($args)*, u10::atan2),
        }
    };
}

/// `a ^ b`: SLEEF's 1-ULP `pow`, except that a lane whose exponent is 2 is the product
/// `a * a` (correctly rounded, as NumPy's `a ** 2`; `pow` may differ from it in the last
/// bit), so that `x ^ 2` compiled to a multiplication has the bits of `pow(x, 2)` whatever
/// the exponent's origin.
#[inline(always)]
fn pow_kernel<S: Simd>(simd: S, a: F64s<S>, b: F64s<S>) -> F64s<S> {
    let general = u10::pow(simd, a, b);
    b.simd_eq(F64s::<S>::splat(simd, 2.0))
        .select(a * a, general)
}

/// `lanes[l] = f(lanes[l])` for every lane, on the SIMD level `level`.
fn unary_at(level: Level, f: Unary, lanes: &mut [f64]) {
    by_unary!(f, over!(level, lanes))
}

/// `a[l] = f(a[l], b[l])` for every lane of `a`, on the SIMD level `level`.
fn binary_at(level: Level, f: Binary, a: &mut [f64], b: &[f64]) {
    by_binary!(f, over2!(level, a, b))
}

/// `lanes[l] = f(lanes[l])` for every lane, on the CPU's best SIMD level.
#[inline]
pub(crate) fn unary(f: Unary, lanes: &mut [f64]) {
    unary_at(Level::new(), f, lanes);
}

/// `a[l] = f(a[l], b[l])` for every lane of `a` (`b` at least as long).
#[inline]
pub(crate) fn binary(f: Binary, a: &mut [f64], b: &[f64]) {
    binary_at(Level::new(), f, a, b);
}

/// Applies `$kernel` to one value on the SIMD level of the token `$simd`: the kernel on a
/// vector of copies of the value, as [`over!`] computes a leftover lane (the same code, so
/// the same bits), with none of its block machinery.
macro_rules! single {
    ($simd:expr, $x:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, x: f64) -> f64 {
            $kernel(simd, F64s::<S>::splat(simd, x)).as_slice()[0]
        }
        let (simd, x) = ($simd, $x);
        simd.vectorize(
            #[inline(always)]
            move || on(simd, x),
        )
    }};
}

/// The same for a kernel of two arguments.
macro_rules! single2 {
    ($simd:expr, $a:expr, $b:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, a: f64, b: f64) -> f64 {
            let (va, vb) = (F64s::<S>::splat(simd, a), F64s::<S>::splat(simd, b));
            $kernel(simd, va, vb).as_slice()[0]
        }
        let (simd, a, b) = ($simd, $a, $b);
        simd.vectorize(
            #[inline(always)]
            move || on(simd, a, b),
        )
    }};
}

/// Applies `$kernel` to the first `$n` lanes of `$lanes` (a `[f64; PACK]`) on the SIMD
/// level of the token `$simd`: as many whole vectors as the `n` lanes need (the lanes after
/// them in the last vector are computed too, on what they hold, and not read), each lane
/// the kernel of its own argument as in [`over!`].
macro_rules! packed {
    ($simd:expr, $lanes:expr, $n:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, lanes: &mut [f64; PACK], n: usize) {
            let w = F64s::<S>::splat(simd, 0.0).as_slice().len();
            for c in lanes.chunks_exact_mut(w).take(n.div_ceil(w)) {
                $kernel(simd, F64s::<S>::from_slice(simd, c)).store_slice(c);
            }
        }
        let (simd, lanes, n) = ($simd, $lanes, $n);
        simd.vectorize(
            #[inline(always)]
            move || on(simd, lanes, n),
        )
    }};
}

/// The same for a kernel of two arguments: `a[l] = f(a[l], b[l])`.
macro_rules! packed2 {
    ($simd:expr, $a:expr, $b:expr, $n:expr, $kernel:path) => {{
        #[inline(always)]
        fn on<S: Simd>(simd: S, a: &mut [f64; PACK], b: &[f64; PACK], n: usize) {
            let w = F64s::<S>::splat(simd, 0.0).as_slice().len();
            let pairs = a.chunks_exact_mut(w).zip(b.chunks_exact(w));
            for (c, o) in pairs.take(n.div_ceil(w)) {
                let (x, y) = (
                    F64s::<S>::from_slice(simd, c),
                    F64s::<S>::from_slice(simd, o),
                );
                $kernel(simd, x, y).store_slice(c);
            }
        }
        let (simd, a, b, n) = ($simd, $a, $b, $n);
        simd.vectorize(
            #[inline(always)]
            move || on(simd, a, b, n),
        )
    }};
}

/// Lanes of one packed kernel call ([`Single::unary_lanes`]): a multiple of every vector
/// length (8 values in AVX-512's, 4 in AVX2's, 2 in SSE's and NEON's).
pub(crate) const PACK: usize = 8;

/// `f(x)` on the SIMD level of `simd`, each function called directly.
#[inline(always)]
fn one_on<S: Simd>(simd: S, f: Unary, x: f64) -> f64 {
    by_unary!(f, single!(simd, x))
}

/// `f(a, b)` on the SIMD level of `simd`.
#[inline(always)]
fn two_on<S: Simd>(simd: S, f: Binary, a: f64, b: f64) -> f64 {
    by_binary!(f, single2!(simd, a, b))
}

/// `f` of the first `n` lanes on the SIMD level of `simd`.
#[inline(always)]
fn lanes_on<S: Simd>(simd: S, f: Unary, lanes: &mut [f64; PACK], n: usize) {
    by_unary!(f, packed!(simd, lanes, n))
}

/// `f(a[l], b[l])` of the first `n` lanes on the SIMD level of `simd`.
#[inline(always)]
fn lanes2_on<S: Simd>(simd: S, f: Binary, a: &mut [f64; PACK], b: &[f64; PACK], n: usize) {
    by_binary!(f, packed2!(simd, a, b, n))
}

/// The SIMD level of single values, found once (by [`Single::new`]) for many calls: a
/// call of [`Single::unary`] goes straight to the function's kernel on that level, with no
/// detection of the CPU and no dispatch over the levels.
///
/// AVX2 where the CPU has AVX-512 too (a 256-bit kernel costs a single value less than a
/// 512-bit one; every level gives the same bits), NEON on aarch64; other CPUs go through
/// the dispatch of the blocks ([`unary_at`]), the same kernels.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Single {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    Avx2(fearless_simd::Avx2),
    #[cfg(target_arch = "aarch64")]
    Neon(fearless_simd::Neon),
    Other(Level),
}

impl Single {
    /// The level of this CPU.
    #[inline]
    pub(crate) fn new() -> Single {
        let best = Level::new();
        #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
        if let Some(avx2) = best.as_avx2() {
            return Single::Avx2(avx2);
        }
        #[cfg(target_arch = "aarch64")]
        if let Some(neon) = best.as_neon() {
            return Single::Neon(neon);
        }
        Single::Other(best)
    }

    /// The level itself.
    #[cfg(test)]
    fn level(self) -> Level {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Single::Avx2(avx2) => Level::Avx2(avx2),
            #[cfg(target_arch = "aarch64")]
            Single::Neon(neon) => Level::Neon(neon),
            Single::Other(level) => level,
        }
    }

    /// `f(x)` for one value: the block kernel on a vector of copies of `x`. Inlined, so
    /// that an evaluator's instruction calls the function's kernel itself.
    #[inline(always)]
    pub(crate) fn unary(self, f: Unary, x: f64) -> f64 {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Single::Avx2(avx2) => one_on(avx2, f, x),
            #[cfg(target_arch = "aarch64")]
            Single::Neon(neon) => one_on(neon, f, x),
            Single::Other(level) => {
                let mut v = [x];
                unary_at(level, f, &mut v);
                v[0]
            }
        }
    }

    /// `f(a, b)` for one pair of values.
    #[inline(always)]
    pub(crate) fn binary(self, f: Binary, a: f64, b: f64) -> f64 {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Single::Avx2(avx2) => two_on(avx2, f, a, b),
            #[cfg(target_arch = "aarch64")]
            Single::Neon(neon) => two_on(neon, f, a, b),
            Single::Other(level) => {
                let mut v = [a];
                binary_at(level, f, &mut v, &[b]);
                v[0]
            }
        }
    }

    /// `lanes[l] = f(lanes[l])` for the first `n` lanes (`n <= PACK`), in as few kernel
    /// calls as the vectors of this level hold them: each lane the bits of
    /// [`Single::unary`] of its value. Inlined, as [`Single::unary`].
    #[inline(always)]
    pub(crate) fn unary_lanes(self, f: Unary, lanes: &mut [f64; PACK], n: usize) {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Single::Avx2(avx2) => lanes_on(avx2, f, lanes, n),
            #[cfg(target_arch = "aarch64")]
            Single::Neon(neon) => lanes_on(neon, f, lanes, n),
            Single::Other(level) => unary_at(level, f, &mut lanes[..n.min(PACK)]),
        }
    }

    /// `a[l] = f(a[l], b[l])` for the first `n` lanes (`n <= PACK`), as
    /// [`Single::unary_lanes`].
    #[inline(always)]
    pub(crate) fn binary_lanes(self, f: Binary, a: &mut [f64; PACK], b: &[f64; PACK], n: usize) {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Single::Avx2(avx2) => lanes2_on(avx2, f, a, b, n),
            #[cfg(target_arch = "aarch64")]
            Single::Neon(neon) => lanes2_on(neon, f, a, b, n),
            Single::Other(level) => {
                let n = n.min(PACK);
                binary_at(level, f, &mut a[..n], &b[..n]);
            }
        }
    }
}

/// `f(x)` for one value (constant folding and the public functions; an evaluator finds
/// its [`Single`] once).
#[inline]
pub(crate) fn one(f: Unary, x: f64) -> f64 {
    Single::new().unary(f, x)
}

/// `f(a, b)` for one pair of values.
#[inline]
pub(crate) fn two(f: Binary, a: f64, b: f64) -> f64 {
    Single::new().binary(f, a, b)
}

macro_rules! public {
    ($($(#[$doc:meta])* $name:ident => $f:expr;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: f64) -> f64 {
            one($f, x)
        }
    )*};
}

public! {
    /// Sine, as the expression `sin(x)` computes it (within 1 ULP).
    sin => Unary::Sin;
    /// Cosine (within 1 ULP).
    cos => Unary::Cos;
    /// Tangent (within 1 ULP).
    tan => Unary::Tan;
    /// Arc sine (within 1 ULP).
    asin => Unary::Asin;
    /// Arc cosine (within 1 ULP).
    acos => Unary::Acos;
    /// Arc tangent (within 1 ULP).
    atan => Unary::Atan;
    /// Hyperbolic sine (within 1 ULP).
    sinh => Unary::Sinh;
    /// Hyperbolic cosine (within 1 ULP).
    cosh => Unary::Cosh;
    /// Hyperbolic tangent (within 1 ULP).
    tanh => Unary::Tanh;
    /// `e^x` (within 1 ULP).
    exp => Unary::Exp;
    /// Natural logarithm, the expression `log(x)` (within 1 ULP).
    ln => Unary::Log;
    /// Real cube root (within 1 ULP).
    cbrt => Unary::Cbrt;
}

macro_rules! public_blocks {
    ($($(#[$doc:meta])* $name:ident => $f:expr;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(lanes: &mut [f64]) {
            unary($f, lanes);
        }
    )*};
}

public_blocks! {
    /// `lanes[l] = sin(lanes[l])` for a whole block at once, on the CPU's widest SIMD
    /// level: each value the bits of [`sin`] of it, in whichever lane it sits (the
    /// evaluator's blocks of a swarm or a sweep; the hand-written limits of
    /// benchmarks/README.md).
    sin_each => Unary::Sin;
    /// [`cos`] of every value of a block, as [`sin_each`].
    cos_each => Unary::Cos;
    /// [`exp`] of every value of a block, as [`sin_each`].
    exp_each => Unary::Exp;
    /// [`cbrt`] of every value of a block, as [`sin_each`].
    cbrt_each => Unary::Cbrt;
}

/// `a[l] = pow(a[l], b[l])` for every lane of `a` (`b` at least as long), as
/// [`sin_each`].
#[inline]
pub fn pow_each(a: &mut [f64], b: &[f64]) {
    binary(Binary::Pow, a, b);
}

/// `a ^ b`, as the expression `a ^ b` and `pow(a, b)` compute it (within 1 ULP; `a ^ 2`
/// is `a * a`, correctly rounded).
#[inline]
pub fn pow(a: f64, b: f64) -> f64 {
    two(Binary::Pow, a, b)
}

/// `atan2(y, x)` (within 1 ULP).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    two(Binary::Atan2, y, x)
}

/// The SIMD level the functions run on, on this CPU: `"avx512"`, `"avx2"`, `"sse4.2"`,
/// `"sse2"`, `"neon"`, ... (the README's Performance section).
pub fn simd_level() -> &'static str {
    level_name(Level::new())
}

fn level_name(level: Level) -> &'static str {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    {
        if level.as_avx512().is_some() {
            return "avx512";
        }
        if level.as_avx2().is_some() {
            return "avx2";
        }
        if level.as_sse4_2().is_some() {
            return "sse4.2";
        }
        if level.as_sse2().is_some() {
            return "sse2";
        }
    }
    #[cfg(target_arch = "aarch64")]
    if level.as_neon().is_some() {
        return "neon";
    }
    "scalar"
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// Arguments of every range: small, the trigonometric reductions' three ranges
    /// (|x| < 15, < 1e14, beyond), subnormal, huge, signed zeros, infinities and NaN.
    fn arguments() -> Vec<f64> {
        let mut xs: Vec<f64> = (0..4000)
            .map(|k| {
                let u = (k as f64 * 0.618_033_988_749_894_9).fract();
                let scale = [1.0, 20.0, 1e6, 1e15, 1e300, 1e-310][k % 6];
                (2.0 * u - 1.0) * scale
            })
            .collect();
        xs.extend([
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.5,
            -1.0,
        ]);
        xs
    }

    /// The levels this CPU can run, best first.
    fn levels() -> Vec<Level> {
        let best = Level::new();
        let mut all = std::vec![best];
        #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
        {
            all.extend(best.as_avx2().map(Level::Avx2));
            all.extend(best.as_sse4_2().map(Level::Sse4_2));
            all.extend(best.as_sse2().map(Level::Sse2));
        }
        all
    }

    fn one_at(level: Level, f: Unary, x: f64) -> f64 {
        let mut v = [x];
        unary_at(level, f, &mut v);
        v[0]
    }

    #[test]
    fn a_lane_does_not_depend_on_its_neighbours_or_its_block() {
        let xs = arguments();
        for f in Unary::ALL {
            let alone: Vec<u64> = xs.iter().map(|&x| one(f, x).to_bits()).collect();
            // Blocks of every fill and offset, so that each argument sits beside arguments
            // of other ranges (a lane beyond 1e14 beside one below 15).
            for fill in [1, 3, 7, 8, 9, 16] {
                for start in 0..fill.min(5) {
                    let mut k = start;
                    while k < xs.len() {
                        let end = (k + fill).min(xs.len());
                        let mut block = xs[k..end].to_vec();
                        unary(f, &mut block);
                        for (l, v) in block.iter().enumerate() {
                            assert_eq!(
                                v.to_bits(),
                                alone[k + l],
                                "{f:?}({}) fill {fill}",
                                xs[k + l]
                            );
                        }
                        k = end;
                    }
                }
            }
        }
    }

    #[test]
    fn the_public_block_functions_are_the_public_functions_value_by_value() {
        let xs = arguments();
        type Pair = (fn(&mut [f64]), fn(f64) -> f64);
        let each: [Pair; 4] = [
            (sin_each, sin),
            (cos_each, cos),
            (exp_each, exp),
            (cbrt_each, cbrt),
        ];
        for (block_fn, one_fn) in each {
            let mut block = xs.clone();
            block_fn(&mut block);
            for (&x, v) in xs.iter().zip(&block) {
                assert_eq!(v.to_bits(), one_fn(x).to_bits(), "at {x}");
            }
        }
        let bs: Vec<f64> = xs.iter().map(|x| (x.abs() + 0.5).min(3.0)).collect();
        let mut a: Vec<f64> = xs.iter().map(|x| x.abs()).collect();
        pow_each(&mut a, &bs);
        for ((&x, &b), v) in xs.iter().zip(&bs).zip(&a) {
            assert_eq!(
                v.to_bits(),
                pow(x.abs(), b).to_bits(),
                "pow({}, {b})",
                x.abs()
            );
        }
    }

    #[test]
    fn a_square_is_the_correctly_rounded_product_in_every_path() {
        let xs = arguments();
        for &a in &xs {
            let want = (a * a).to_bits();
            assert_eq!(pow(a, 2.0).to_bits(), want, "pow({a}, 2)");
            for level in levels() {
                let mut v = [a];
                binary_at(level, Binary::Pow, &mut v, &[2.0]);
                assert_eq!(v[0].to_bits(), want, "pow({a}, 2) at {}", level_name(level));
            }
        }
        // A block with exponents 2 between others: the squares are products, the others
        // SLEEF's pow, lane by lane.
        let bs: Vec<f64> = (0..xs.len())
            .map(|k| [2.0, 0.5, 3.0, 2.0, -1.0][k % 5])
            .collect();
        let mut a: Vec<f64> = xs.iter().map(|x| x.abs()).collect();
        pow_each(&mut a, &bs);
        for ((x, &b), v) in xs.iter().zip(&bs).zip(&a) {
            let x = x.abs();
            let want = if b == 2.0 {
                x * x
            } else {
                Single::new().binary(Binary::Pow, x, b)
            };
            assert_eq!(v.to_bits(), want.to_bits(), "pow({x}, {b})");
        }
        // The kernel itself, where the exponent is not 2, is SLEEF's: 1.1^3 is not the
        // product of three.
        assert!((pow(1.1, 3.0) - 1.331).abs() < 1e-15);
    }

    #[test]
    fn every_simd_level_of_this_cpu_gives_the_same_bits() {
        let xs = arguments();
        let levels = levels();
        for f in Unary::ALL {
            for &x in &xs {
                let want = one(f, x).to_bits();
                for &level in &levels {
                    assert_eq!(
                        one_at(level, f, x).to_bits(),
                        want,
                        "{f:?}({x}) at {}",
                        level_name(level)
                    );
                }
            }
        }
        for &level in &levels {
            for (a, b) in [(2.5, 0.3), (0.7, -1.5), (-8.0, 1.0 / 3.0), (1e-300, 0.5)] {
                let mut v = [a];
                binary_at(level, Binary::Pow, &mut v, &[b]);
                assert_eq!(v[0].to_bits(), pow(a, b).to_bits());
            }
        }
    }

    #[test]
    fn the_single_value_path_gives_the_bits_of_the_blocks_leftover_lane() {
        // `Single` calls each kernel directly; a block's leftover lane (a block of one)
        // goes through the dispatch of `unary_at` on the same level: the same bits.
        let xs = arguments();
        let single = Single::new();
        let level = single.level();
        for f in Unary::ALL {
            for &x in &xs {
                assert_eq!(
                    single.unary(f, x).to_bits(),
                    one_at(level, f, x).to_bits(),
                    "{f:?}({x}) at {}",
                    level_name(level)
                );
            }
        }
        for f in [Binary::Pow, Binary::Atan2] {
            for &a in xs.iter().step_by(7) {
                for &b in xs.iter().step_by(331) {
                    let mut v = [a];
                    binary_at(level, f, &mut v, &[b]);
                    assert_eq!(
                        single.binary(f, a, b).to_bits(),
                        v[0].to_bits(),
                        "{f:?}({a}, {b})"
                    );
                }
            }
        }
    }

    #[test]
    fn packed_lanes_give_the_bits_of_single_values() {
        // Every lane of a packed call is its value alone, whatever the other lanes and
        // the lanes past `n` (which the last vector computes too) hold.
        let xs = arguments();
        let single = Single::new();
        for n in [1, 3, 4, 5, PACK] {
            for f in Unary::ALL {
                for part in xs.chunks(n) {
                    let mut lanes = [1e300; PACK];
                    lanes[..part.len()].copy_from_slice(part);
                    single.unary_lanes(f, &mut lanes, part.len());
                    for (l, &x) in part.iter().enumerate() {
                        let alone = single.unary(f, x).to_bits();
                        assert_eq!(lanes[l].to_bits(), alone, "{f:?}({x}) of {n}");
                    }
                }
            }
            for f in [Binary::Pow, Binary::Atan2] {
                let (a, b): (Vec<f64>, Vec<f64>) = xs
                    .iter()
                    .step_by(3)
                    .zip(xs.iter().rev().step_by(5))
                    .map(|(&a, &b)| (a, b))
                    .unzip();
                for (pa, pb) in a.chunks(n).zip(b.chunks(n)) {
                    let (mut la, mut lb) = ([-0.5; PACK], [f64::NAN; PACK]);
                    la[..pa.len()].copy_from_slice(pa);
                    lb[..pb.len()].copy_from_slice(pb);
                    single.binary_lanes(f, &mut la, &lb, pa.len());
                    for (l, (&a, &b)) in pa.iter().zip(pb).enumerate() {
                        let alone = single.binary(f, a, b).to_bits();
                        assert_eq!(la[l].to_bits(), alone, "{f:?}({a}, {b}) of {n}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_functions_are_close_to_the_c_library_and_exact_where_it_is() {
        // A sanity check only (tests/test_ulp.py measures the error against mpmath): within
        // 2 ULP of the C library, which is itself within 1 ULP.
        let xs: Vec<f64> = (1..2000).map(|k| k as f64 * 0.00731 - 7.0).collect();
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        for &x in &xs {
            assert!(ulps(sin(x), x.sin()) <= 2, "sin({x})");
            assert!(ulps(cos(x), x.cos()) <= 2, "cos({x})");
            assert!(ulps(exp(x), x.exp()) <= 2, "exp({x})");
            assert!(ulps(cbrt(x), x.cbrt()) <= 2, "cbrt({x})");
            assert!(ulps(atan2(x, 0.3), x.atan2(0.3)) <= 2, "atan2({x})");
            assert!(ulps(pow(x.abs(), 0.7), x.abs().powf(0.7)) <= 2, "pow({x})");
        }
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(cbrt(-8.0), -2.0);
        assert_eq!(pow(2.0, 10.0), 1024.0);
        assert!(ln(-1.0).is_nan() && sin(f64::INFINITY).is_nan());
        assert!(!simd_level().is_empty());
    }
}
