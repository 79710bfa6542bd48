//! The fractional-power reaching law `r(s) = K |s|^tau sign(s)` (eq. 13).

use crate::error::{ConfigError, finite, positive};
use crate::real::Real;

/// Validated gains of the reaching law: `K > 0`, `tau in (0, 1)`.
///
/// `tau = 0.5` (the paper's) evaluates `|s|^tau` as `sqrt(|s|)`: correctly rounded, where
/// the C library's `pow` is off by one unit in the last place for about one argument in
/// a thousand, and what NumPy computes for an array `** 0.5`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachingLaw<T> {
    k: T,
    tau: T,
}

impl<T: Real> ReachingLaw<T> {
    /// Builds the law; the error names `K` or `tau`.
    pub fn new(k: T, tau: T) -> Result<Self, ConfigError> {
        positive("K", k)?;
        finite("tau", tau)?;
        if !(tau > T::zero() && tau < T::one()) {
            return Err(ConfigError::OutOfRange {
                field: "tau",
                value: tau.to_f64(),
                expected: "in (0, 1)",
            });
        }
        Ok(Self { k, tau })
    }

    /// The gain `K`.
    pub fn k(&self) -> T {
        self.k
    }

    /// The exponent `tau`.
    pub fn tau(&self) -> T {
        self.tau
    }

    /// `K |s|^tau sign(s)` for one component; exactly 0 at `s = 0`.
    #[inline]
    pub fn scalar(&self, s: T) -> T {
        if self.is_root() {
            self.scalar_with(s, |a| a.sqrt())
        } else {
            self.scalar_with(s, |a| a.powf(self.tau))
        }
    }

    /// `tau = 1/2`: [`ReachingLaw::scalar`] takes `|s|^tau` as `sqrt(|s|)`.
    #[inline(always)]
    pub(crate) fn is_root(&self) -> bool {
        self.tau == T::one() / (T::one() + T::one())
    }

    /// [`ReachingLaw::scalar`] with `|s|^tau` as `power(|s|)` (the square root when
    /// [`ReachingLaw::is_root`], else `powf`), without a branch: a caller running it over
    /// many values chooses `power` once.
    #[inline(always)]
    pub(crate) fn scalar_with(&self, s: T, power: impl Fn(T) -> T) -> T {
        // `K p sign(s)` for s != 0, as a select on the sign rather than a branch (a
        // chattering sigma flips its sign unpredictably; the same bits: a product with
        // -1 is a negation); exactly 0 at s = 0.
        let r = self.k * power(s.abs());
        let r = if s < T::zero() { -r } else { r };
        if s == T::zero() { T::zero() } else { r }
    }

    /// Element-wise law: `out[j] = r(s[j])`.
    #[inline]
    pub fn apply(&self, s: &[T], out: &mut [T]) {
        for (o, &v) in out.iter_mut().zip(s) {
            *o = self.scalar(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_and_errors() {
        let r = ReachingLaw::<f64>::new(15.0, 0.5).unwrap();
        assert_eq!(r.scalar(0.0), 0.0);
        assert!((r.scalar(4.0) - 30.0).abs() < 1e-12);
        assert!((r.scalar(-9.0) + 45.0).abs() < 1e-12);
        let r32 = ReachingLaw::<f32>::new(2.0, 0.25).unwrap();
        assert!((r32.scalar(16.0) - 4.0).abs() < 1e-5);
        assert_eq!(ReachingLaw::<f64>::new(0.0, 0.5).unwrap_err().field(), "K");
        assert_eq!(
            ReachingLaw::<f64>::new(1.0, 1.0).unwrap_err().field(),
            "tau"
        );
        assert_eq!(
            ReachingLaw::<f64>::new(1.0, f64::NAN).unwrap_err().field(),
            "tau"
        );
    }
}
