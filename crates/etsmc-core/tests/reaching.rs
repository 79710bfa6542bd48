//! The reaching law at the paper's `tau = 0.5` is `K sqrt(|s|) sign(s)` with the square
//! root correctly rounded, checked exactly: `y` is the nearest double to `sqrt(x)` when
//! the exact residual `y^2 - x` (an FMA, exact here) is the smallest of `y` and its two
//! neighbours. The C library's `pow(x, 0.5)` misses this for about one `x` in a thousand.

use etsmc_core::ReachingLaw;

fn is_nearest_root(y: f64, x: f64) -> bool {
    let residual = |v: f64| v.mul_add(v, -x).abs();
    let (below, above) = (
        f64::from_bits(y.to_bits() - 1),
        f64::from_bits(y.to_bits() + 1),
    );
    residual(y) <= residual(below) && residual(y) <= residual(above)
}

#[test]
fn half_power_is_the_correctly_rounded_square_root() {
    let r = ReachingLaw::<f64>::new(1.0, 0.5).unwrap();
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    for _ in 0..200_000 {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        // |s| spread over [1e-8, 1e8), as sliding variables are.
        let x = 10f64.powf((seed >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0);
        let y = r.scalar(x);
        assert!(
            is_nearest_root(y, x),
            "r({x:e}) = {y:e} is not the nearest root"
        );
        assert_eq!(r.scalar(-x), -y);
    }
    let k = ReachingLaw::<f64>::new(15.0, 0.5).unwrap();
    assert_eq!(k.scalar(4.0), 30.0);
    assert_eq!(k.scalar(0.0), 0.0);
    // Other exponents keep pow.
    let q = ReachingLaw::<f64>::new(1.0, 0.25).unwrap();
    assert_eq!(q.scalar(16.0), 16f64.powf(0.25));
}
