//! The scalar type of the core: `f32` or `f64`, through nalgebra's `RealField`.

use nalgebra::RealField;

/// A real scalar the agent computes in (`f32` on a microcontroller, `f64` in the harness).
///
/// Every `RealField + Copy` type qualifies; the elementary functions come from
/// `libm` when `std` is absent, so the same code runs with and without `std`.
pub trait Real: RealField + Copy {
    /// Converts an `f64` constant into this type (rounding for `f32`).
    #[inline]
    fn lit(x: f64) -> Self {
        nalgebra::convert(x)
    }
    /// Converts to `f64` (exact for `f32` and `f64`).
    #[inline]
    fn to_f64(self) -> f64 {
        nalgebra::try_convert(self).unwrap_or(f64::NAN)
    }
}

impl<T: RealField + Copy> Real for T {}

/// Euclidean norm of a slice.
#[inline]
pub fn norm<T: Real>(v: &[T]) -> T {
    if v.len() == 1 {
        return v[0].abs();
    }
    let mut acc = T::zero();
    for &x in v {
        acc += x * x;
    }
    acc.sqrt()
}

/// Sign with `sign(0) = 0` (the reaching law must vanish on the surface).
#[inline]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// `true` when the elapsed time has reached `interval`, with the relative slack
/// `1e-9 * interval` of README, Semantics so that `periodic(dt)` fires at every step
/// despite rounding in `k * dt`.
#[inline]
pub fn elapsed_reached<T: Real>(elapsed: T, interval: T) -> bool {
    elapsed >= interval - T::lit(1e-9) * interval
}

/// `dst.copy_from_slice(src)` without a call to `memcpy` for one or two values: the
/// harness's m is not known at compile time, and for m = 1 (and a broadcast's state and
/// rate, 2 values) the call costs more than the copy.
#[inline(always)]
pub(crate) fn copy_short<T: Copy>(dst: &mut [T], src: &[T]) {
    match (&mut *dst, src) {
        ([d], [s]) => *d = *s,
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        _ => dst.copy_from_slice(src),
    }
}
